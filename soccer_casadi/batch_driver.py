"""The C event loop of the batch kernel (appended to the generated model code).

It is :meth:`soccer_casadi.simulate.Simulator.run` written in C for many kicks
at once, one OpenMP thread per share of the kicks:

* fixed steps of at most ``h_max[phase]`` (ending on the output grid when one
  is asked for), each a generated Runge-Kutta step that also returns every
  guard's value and rate at its end;
* a step reaches at most 1.5 times as far as the linear prediction
  ``g / -dg/dt`` of an armed, falling guard's crossing. A guard that is
  concave on its way down (a falling ball's height) crosses before that
  prediction, so this costs nothing; one that approaches zero ever more
  slowly (a rolling ball's speed, whose dynamics has a kink at zero) is
  approached in shrinking steps and never stepped over;
* the same guard rules: an armed guard (positive, not just fired) that is no
  longer positive has crossed; an armed guard whose rate turned from - to +
  has an interior minimum, located by Illinois regula falsi on the rate, and
  is bracketed before it if it dipped to <= 0; an unarmed guard is watched
  for an interior maximum above zero; a guard already <= 0 and falling when a
  phase begins fires at once;
* brackets closed by safeguarded Newton iteration on the guard of the
  Runge-Kutta step of variable length, to 1e-10 s, started from the root of
  the cubic Hermite interpolant of the guard's end values and rates;
* a switch into ROLL from another phase counts as a ``rolling`` event.

The dispatch functions ``sc_advance``, ``sc_guards``, ``sc_reset`` and the
tables ``sc_ng``, ``sc_kind``, ``sc_switching`` come from
:mod:`soccer_casadi.batch_codegen`.
"""

DRIVER_SOURCE = r"""
/* ---- batch driver (soccer_casadi/batch_driver.py) ---- */
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#define SC_NX 9
#define SC_PHASE_ROLL 3
#define SC_PHASE_REST 4
#define SC_STOP (-1)
#define SC_NKINDS 6
#define SC_KIND_TOUCHDOWN 2
#define SC_KIND_APEX 1
#define SC_KIND_ROLLING 4
#define SC_KIND_REST 5
#define SC_EVENT_TOL 1e-10
#define SC_MAX_ITER 100
/* a step reaches at most this many times the linear prediction of a falling guard's crossing */
#define SC_GUARD_REACH 1.5

enum { SC_OK = 0, SC_RUNAWAY = 1, SC_NOT_FINITE = 2, SC_BAD_RESET = 3 };

typedef struct {
  int phase;
  double t0;
  const double* x0;
  const double* p;
  double* w;
} sc_span;

/* state, guard j value and rate after tau from the span start */
static void sc_at(const sc_span* s, int j, double tau, double* x, double* g, double* r) {
  double gv[SC_MAXG], rv[SC_MAXG];
  sc_advance(s->phase, s->t0, s->x0, s->p, tau, x, gv, rv, s->w);
  *g = gv[j];
  *r = rv[j];
}

static double sc_rate_root(const sc_span* s, int j, double a, double b) {
  double x[SC_NX], g, ra, rb, rc;
  sc_at(s, j, a, x, &g, &ra);
  sc_at(s, j, b, x, &g, &rb);
  int side = 0;
  for (int it = 0; it < SC_MAX_ITER; ++it) {
    double c = (rb != ra) ? b - rb * (b - a) / (rb - ra) : 0.5 * (a + b);
    if (!(a < c && c < b)) c = 0.5 * (a + b);
    sc_at(s, j, c, x, &g, &rc);
    if ((rc > 0) == (rb > 0)) {
      b = c; rb = rc;
      if (side == -1) ra *= 0.5;
      side = -1;
    } else {
      a = c; ra = rc;
      if (side == 1) rb *= 0.5;
      side = 1;
    }
    if (b - a < 1e-9) break;
  }
  return 0.5 * (a + b);
}

/* root in (0, 1) of the cubic Hermite interpolant of g on [a, a + L] with
   end values and rates (ga > 0 >= gb): the first guess for Newton */
static double sc_hermite_root(double ga, double ra, double gb, double rb, double L) {
  double s = ga / (ga - gb);
  for (int it = 0; it < 4; ++it) {
    double s2 = s * s, s3 = s2 * s;
    double p = (2 * s3 - 3 * s2 + 1) * ga + (s3 - 2 * s2 + s) * L * ra + (-2 * s3 + 3 * s2) * gb + (s3 - s2) * L * rb;
    double dp = (6 * s2 - 6 * s) * ga + (3 * s2 - 4 * s + 1) * L * ra + (-6 * s2 + 6 * s) * gb + (3 * s2 - 2 * s) * L * rb;
    if (dp >= 0) break;
    double next = s - p / dp;
    if (!(next > 0 && next < 1)) break;
    s = next;
  }
  return s;
}

/* close g(a) > 0 >= g(b) from the end values; returns tau, state at tau in xb
   (xb holds the state at b on entry). Newton steps are nudged a quarter
   tolerance past the root so that the iterate lands on the fired side; it
   stops there once the Newton step to the root is within the tolerance. */
static double sc_guard_root(const sc_span* s, int j, double a, double ga, double ra,
                            double b, double gb, double rb, double* xb) {
  double x[SC_NX], g, r;
  double tau = a + (b - a) * sc_hermite_root(ga, ra, gb, rb, b - a);
  for (int it = 0; it < SC_MAX_ITER; ++it) {
    if (!(a < tau && tau < b)) tau = 0.5 * (a + b);
    sc_at(s, j, tau, x, &g, &r);
    if (g > 0.0) {
      a = tau;
    } else {
      b = tau;
      memcpy(xb, x, sizeof(x));
      if (r < 0 && g >= r * SC_EVENT_TOL) break; /* fired side, root within tolerance */
    }
    if (b - a <= SC_EVENT_TOL) break;
    if (r < 0) {
      double step = -g / r;
      tau = tau + step + copysign(0.25 * SC_EVENT_TOL, step != 0 ? step : 1.0);
    } else {
      tau = 0.5 * (a + b);
    }
  }
  return b;
}

/* earliest crossing in (0, h]: returns guard index or -1; tau and state out */
static int sc_first_crossing(const sc_span* s, int ng, const double* g0, const double* r0,
                             const double* x1, const double* g1, const double* r1, unsigned disarmed,
                             double h, double* tau_out, double* x_out) {
  int best = -1;
  double best_tau = 0.0, x[SC_NX], xm[SC_NX], gm, rm;
  for (int j = 0; j < ng; ++j) {
    double a = 0.0, ga = 0.0, ra = 0.0, b = 0.0, gb = 0.0, rb = 0.0;
    int have = 0;
    int armed = g0[j] > 0.0 && !((disarmed >> j) & 1u);
    if (armed) {
      if (g1[j] <= 0.0) {
        a = 0.0; ga = g0[j]; ra = r0[j]; b = h; gb = g1[j]; rb = r1[j];
        memcpy(x, x1, sizeof(x));
        have = 1;
      } else if (r0[j] < 0.0 && r1[j] > 0.0) {
        double tmin = sc_rate_root(s, j, 0.0, h);
        sc_at(s, j, tmin, xm, &gm, &rm);
        if (gm <= 0.0) {
          a = 0.0; ga = g0[j]; ra = r0[j]; b = tmin; gb = gm; rb = rm;
          memcpy(x, xm, sizeof(x));
          have = 1;
        }
      }
    } else if (g1[j] <= 0.0 && r0[j] > 0.0 && r1[j] < 0.0) {
      double tmax = sc_rate_root(s, j, 0.0, h);
      sc_at(s, j, tmax, xm, &gm, &rm);
      if (gm > 0.0) {
        a = tmax; ga = gm; ra = rm; b = h; gb = g1[j]; rb = r1[j];
        memcpy(x, x1, sizeof(x));
        have = 1;
      }
    }
    if (!have) continue;
    if (best >= 0 && a >= best_tau) continue;
    double tau = sc_guard_root(s, j, a, ga, ra, b, gb, rb, x);
    if (best < 0 || tau < best_tau) {
      best = j;
      best_tau = tau;
      memcpy(x_out, x, sizeof(x));
    }
  }
  *tau_out = best_tau;
  return best;
}

typedef struct {
  double* landing;   /* t, x, y, z */
  double* apex;      /* t, x, y, z */
  double* rest;      /* t, x, y, z */
  int* counts;       /* SC_NKINDS */
  double* final_state; /* t, 9 states */
  int* final_phase;
  int* status;
  double* samples;   /* n_grid x 9 or NULL */
  int* sample_phase; /* n_grid or NULL */
} sc_out;

static void sc_record(double* slot, double t, const double* x) {
  if (slot[0] == slot[0]) return; /* first one only: slot starts NaN */
  slot[0] = t; slot[1] = x[0]; slot[2] = x[1]; slot[3] = x[2];
}

static void sc_sample(sc_out* o, int n_grid, int k, const double* x, int phase) {
  if (!o->samples || k >= n_grid) return;
  memcpy(o->samples + (size_t) k * SC_NX, x, SC_NX * sizeof(double));
  o->sample_phase[k] = phase;
}

static void sc_run_one(const double* x_init, int phase, const double* p, const double* h_max,
                       double t_end, double dt, int n_grid, int max_events, sc_out* o) {
  double w[SC_SZ_W];
  double x[SC_NX], x1[SC_NX], xe[SC_NX], xp[SC_NX];
  double g0[SC_MAXG + 1], r0[SC_MAXG + 1], g1[SC_MAXG + 1], r1[SC_MAXG + 1];
  double nan = NAN;
  for (int i = 0; i < 4; ++i) o->landing[i] = o->apex[i] = o->rest[i] = nan;
  memset(o->counts, 0, SC_NKINDS * sizeof(int));
  *o->status = SC_OK;
  memcpy(x, x_init, sizeof(x));
  double t = 0.0;
  int grid_index = 1, n_events = 0, fresh = 1;
  unsigned disarmed = 0u;
  sc_sample(o, n_grid, 0, x, phase);
  while (t < t_end && phase != SC_PHASE_REST) {
    int ng = sc_ng[phase];
    int fire = -1;
    double t_fire = t;
    if (fresh) {
      fresh = 0;
      sc_guards(phase, t, x, p, g0, r0, w);
      for (int j = 0; j < ng; ++j) {
        if (!((disarmed >> j) & 1u) && g0[j] <= 0.0 && r0[j] < 0.0) { fire = j; break; }
      }
      if (fire >= 0) memcpy(xe, x, sizeof(x));
    }
    if (fire < 0) {
      double t_next = t + h_max[phase];
      double next_grid = INFINITY;
      if (dt > 0.0) {
        next_grid = grid_index * dt;
        while (next_grid <= t + 1e-12 * fmax(1.0, t)) { ++grid_index; next_grid = grid_index * dt; }
        if (next_grid < t_next) t_next = next_grid;
      }
      for (int j = 0; j < ng; ++j) {
        if (g0[j] > 0.0 && r0[j] < 0.0 && !((disarmed >> j) & 1u)) {
          double reach = t + SC_GUARD_REACH * g0[j] / -r0[j];
          if (reach < t_next) t_next = reach;
        }
      }
      if (t_end < t_next) t_next = t_end;
      double h = t_next - t;
      sc_advance(phase, t, x, p, h, x1, g1, r1, w);
      sc_span span = {phase, t, x, p, w};
      double tau = 0.0;
      fire = sc_first_crossing(&span, ng, g0, r0, x1, g1, r1, disarmed, h, &tau, xe);
      if (fire < 0) {
        int finite = 1;
        for (int i = 0; i < SC_NX; ++i) finite &= isfinite(x1[i]);
        if (!finite) { *o->status = SC_NOT_FINITE; break; }
        for (int j = 0; j < ng; ++j) if (g1[j] > 0.0) disarmed &= ~(1u << j);
        t = t_next;
        memcpy(x, x1, sizeof(x));
        memcpy(g0, g1, sizeof(g1));
        memcpy(r0, r1, sizeof(r1));
        if (dt > 0.0 && fabs(t - next_grid) <= 1e-12 * fmax(1.0, t)) {
          sc_sample(o, n_grid, grid_index, x, phase);
        }
        continue;
      }
      t_fire = t + tau;
    }
    /* fire guard `fire` at t_fire with state xe */
    int code = sc_reset(phase, fire, t_fire, xe, p, xp, w);
    int kind = (code == SC_PHASE_ROLL && phase != SC_PHASE_ROLL) ? SC_KIND_ROLLING : sc_kind[phase][fire];
    o->counts[kind] += 1;
    if (kind == SC_KIND_TOUCHDOWN) sc_record(o->landing, t_fire, xe);
    else if (kind == SC_KIND_APEX) sc_record(o->apex, t_fire, xe);
    else if (kind == SC_KIND_REST) sc_record(o->rest, t_fire, xe);
    t = t_fire;
    fresh = 1;
    if (++n_events > max_events) { *o->status = SC_RUNAWAY; memcpy(x, xe, sizeof(x)); break; }
    if (code == SC_STOP) { memcpy(x, xe, sizeof(x)); break; }
    if (code < 0 || code > SC_PHASE_REST) { *o->status = SC_BAD_RESET; memcpy(x, xe, sizeof(x)); break; }
    disarmed = sc_switching[phase][fire] ? 0u : (1u << fire);
    phase = code;
    memcpy(x, xp, sizeof(x));
  }
  o->final_state[0] = t;
  memcpy(o->final_state + 1, x, sizeof(x));
  *o->final_phase = phase;
}

CASADI_SYMBOL_EXPORT int sc_batch(long n, const double* x0, const int* phase0, const double* p, long p_stride,
                                  const double* h_max, double t_end, double dt, int n_grid, int max_events,
                                  int n_threads, double* landing, double* apex, double* rest, int* counts,
                                  double* final_state, int* final_phase, int* status,
                                  double* samples, int* sample_phase) {
#ifdef _OPENMP
  if (n_threads > 0) omp_set_num_threads(n_threads);
  #pragma omp parallel for schedule(dynamic, 64)
#endif
  for (long i = 0; i < n; ++i) {
    sc_out o = {landing + 4 * i, apex + 4 * i, rest + 4 * i, counts + SC_NKINDS * i,
                final_state + (SC_NX + 1) * i, final_phase + i, status + i,
                samples ? samples + (size_t) i * n_grid * SC_NX : 0,
                sample_phase ? sample_phase + (size_t) i * n_grid : 0};
    sc_run_one(x0 + SC_NX * i, phase0[i], p + p_stride * i, h_max, t_end, dt, n_grid, max_events, &o);
  }
  return 0;
}

CASADI_SYMBOL_EXPORT int sc_n_params(void) { return SC_NP; }
"""
