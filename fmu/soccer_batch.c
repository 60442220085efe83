/* The batch kernel's event loop: many kicks at once, one OpenMP thread per share of them.
 *
 * Included at the end of the translation unit that soccer_casadi/batch/codegen.py
 * generates for one model, so gcc inlines the model into the loop; that unit
 * provides the generated Runge-Kutta steps and dispatch (sc_advance, sc_guards,
 * sc_jet, sc_kinks, sc_widths, sc_rhs, sc_reset, sc_lanes_adv, and the launch map sc_launch), the tables sc_dense, sc_n_kinks and
 * sc_laned, SC_NP, SC_MAX_KINKS, SC_SZ_W and SC_LANES, and includes soccer_automaton.h (phase and kind codes,
 * guards per phase), and includes the shared event engine soccer_events.c just
 * before this file, which finds the guard crossings (soccer_events.h).
 *
 * It is simulator.Simulator.run written in C:
 *
 * - fixed steps of at most h_max[phase] (ending on the output grid when one is
 *   asked for), each a generated Runge-Kutta step that also returns every
 *   guard's value and rate and the right-hand side at its end, the first stage of
 *   the next step (after an event it is evaluated anew, sc_rhs);
 * - in the phases with kink functions (sc_n_kinks: FLIGHT), a step over which one
 *   changes sign (a branch of the right-hand side switches), or over which a norm of
 *   the right-hand side comes closer to zero than the step can follow (a turn,
 *   sc_n_turns: the air-relative speed at the apex of a vertical bounce), is cut at
 *   the estimate of the crossing (the zero of the kink's parabola through its values
 *   at the step's ends and at the start of the step before; linear in a phase's first
 *   step, and then refined once on the cut step) and taken again; that kink is not
 *   looked at for the cut step and the one after it, which starts next to it (codegen.py);
 *   a kink of some width w (a smooth transition, the crisis's softplus) is crossed in
 *   steps no longer than its kink function takes to change by SC_NEAR_WIDTHS w;
 * - a step reaches at most SC_GUARD_REACH times the linear prediction
 *   g / -dg/dt of an armed, falling guard's crossing. A guard that is concave
 *   on its way down (a falling ball's height) crosses before that prediction,
 *   so this costs nothing; one that approaches zero ever more slowly (a rolling
 *   ball's speed, whose dynamics has a kink at zero) is approached in
 *   shrinking steps and never stepped over;
 * - the event engine's rules and root finder, with the guard at tau given by
 *   the Runge-Kutta step of length tau itself (so an event is located on the
 *   polynomial the integration follows);
 * - in the dense phases (sc_dense: FLIGHT) the smooth guards (sa_guard_smooth:
 *   the apex, the touchdown) instead on the step's quintic Hermite interpolant
 *   (the state, its first and second derivatives at both ends from sc_jet),
 *   without re-integrating; a smooth passive guard (sa_guard_passive: the apex)
 *   is recorded there and the step goes on, so only switching events end a
 *   step; a guard with a kink (a goal post's distance) stays on the step;
 * - an event that switches into a phase with an entry kind (sa_entry_kind:
 *   ROLL) from another counts as that kind (rolling);
 * - kicks are run in blocks of 64 per OpenMP task and, with SC_LANES defined,
 *   SC_LANES at a time: the kicks whose next step is in the same phase are
 *   advanced together by one vectorised lane step (sc_lanes_adv), and each
 *   kick's event logic (sc_plan before a step, sc_complete after it, sc_fire)
 *   runs on its own between lane steps;
 * - plane crossings: for each of P vertical planes n_x x + n_z z = d given per
 *   kick, the first time the ball centre goes from n.x < d to n.x >= d, and
 *   where, located on the same quintic interpolant of the step (a step that
 *   crosses a plane and comes back is not seen).
 */
#include <math.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "soccer_events.h"

/* the library is built with -fvisibility=hidden (calls inside it are direct
   and inlined); only the entry points are exported */
#if defined(__GNUC__)
#define SC_EXPORT __attribute__((visibility("default")))
#else
#define SC_EXPORT
#endif
#define SC_NX SA_NX
/* a step reaches at most this many times the linear prediction of a falling guard's crossing */
#define SC_GUARD_REACH 1.5
/* a kink this close to a step's start or end (as a fraction of it) does not cut the step */
#define SC_KINK_MARGIN 1e-3
/* a kink of width w > 0 (codegen.kink_widths) is a transition: the steps that end at it,
   and the SC_NEAR_STEPS after it, are no longer than the time its kink function takes to
   change by SC_NEAR_WIDTHS w */
#define SC_NEAR_WIDTHS 3.0
#define SC_NEAR_STEPS 2
/* a kick whose steps are this many times in a row no longer than the event time tolerance
   makes no progress (a guard approached by ever shorter guard-reach steps) */
#define SC_MAX_SHORT_STEPS 64
/* most Newton steps of a root on a quintic */
#define SC_MAX_NEWTON 100
#if SA_MAX_GUARDS > 32
#error "the disarmed guards are a 32-bit mask: at most 32 guards per phase"
#endif
#if SC_MAX_KINKS > 64
#error "the kinks not looked at are a 64-bit mask: at most 64 kink values per phase"
#endif

enum { SC_OK = 0, SC_RUNAWAY = 1, SC_NOT_FINITE = 2, SC_BAD_RESET = 3, SC_STALLED = 4 };

/* ---- the guards of a Runge-Kutta step of variable length ---- */

typedef struct {
  int phase;
  double t0;
  const double* x0;
  const double* f0; /* the right-hand side at (t0, x0) */
  const double* p;
  double* w;
} sc_span;

/* SeGuardFn: guard j after the Runge-Kutta step of length tau from the span start */
static int sc_step_guard(void* context, int j, double tau, double* g, double* r) {
  const sc_span* s = (const sc_span*) context;
  double x[SC_NX], gv[SA_MAX_GUARDS], rv[SA_MAX_GUARDS], cv[SC_MAX_KINKS], fv[SC_NX];
  sc_advance(s->phase, s->t0, s->x0, s->p, tau, s->f0, x, gv, rv, cv, fv, s->w);
  *g = gv[j];
  *r = rv[j];
  return !(isfinite(*g) && isfinite(*r));
}

/* ---- dense output: quintic Hermite interpolant of a step ---- */

/* jet at one end of a step: state derivatives and guard value, rate, second rate */
typedef struct {
  double f[SC_NX], fd[SC_NX], g[SA_MAX_GUARDS], r[SA_MAX_GUARDS], q[SA_MAX_GUARDS];
} sc_jetv;

/* monomial coefficients in s = tau / h of the quintic with values y, first
   derivatives d (= h dy/dt) and second derivatives e (= h^2 d2y/dt2) at s = 0, 1 */
static void sc_quintic(double y0, double d0, double e0, double y1, double d1, double e1, double* c) {
  double dy = y1 - y0;
  c[0] = y0;
  c[1] = d0;
  c[2] = 0.5 * e0;
  c[3] = 10 * dy - 6 * d0 - 4 * d1 - 1.5 * e0 + 0.5 * e1;
  c[4] = -15 * dy + 8 * d0 + 7 * d1 + 1.5 * e0 - e1;
  c[5] = 6 * dy - 3 * d0 - 3 * d1 - 0.5 * e0 + 0.5 * e1;
}

static double sc_poly(const double* c, double s) {
  return c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
}

static double sc_dpoly(const double* c, double s) {
  return c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])));
}

/* the quintic of guard j over a step of length h */
static void sc_guard_quintic(const sc_jetv* a, const sc_jetv* b, int j, double h, double* c) {
  sc_quintic(a->g[j], h * a->r[j], h * h * a->q[j], b->g[j], h * b->r[j], h * h * b->q[j], c);
}

/* state at s in [0, 1] of the step x0 -> x1 of length h */
static void sc_dense_state(const double* x0, const sc_jetv* a, const double* x1, const sc_jetv* b,
                           double h, double s, double* x) {
  double c[6];
  for (int i = 0; i < SC_NX; ++i) {
    sc_quintic(x0[i], h * a->f[i], h * h * a->fd[i], x1[i], h * b->f[i], h * h * b->fd[i], c);
    x[i] = sc_poly(c, s);
  }
}

/* the root in [a, b] of the quintic c in s = tau / h with c(a) > 0 >= c(b), to tol (in s), on
   the fired side: the engine's Newton steps on the polynomial itself (through the SeStep
   callback, the root finding of a kick took twice as long) */
static double sc_poly_root(const double* c, double a, double b, double tol) {
  double pa = sc_poly(c, a), pb = sc_poly(c, b);
  double s = (pa != pb) ? a + pa * (b - a) / (pa - pb) : 0.5 * (a + b);
  if (!(a < s && s < b)) s = 0.5 * (a + b);
  for (int it = 0; it < SC_MAX_NEWTON; ++it) {
    if (se_newton(sc_poly(c, s), sc_dpoly(c, s), tol, &a, &b, &s)) break;
  }
  return b;
}

/* SeGuardFn on quintics: c[j] is guard j's quintic in s = tau / h over a step of length h */
typedef struct {
  double c[SA_MAX_GUARDS][6];
  double h;
} sc_quintics;

static int sc_quintic_guard(void* context, int j, double tau, double* g, double* r) {
  const sc_quintics* q = (const sc_quintics*) context;
  *g = sc_poly(q->c[j], tau / q->h);
  *r = sc_dpoly(q->c[j], tau / q->h) / q->h;
  return 0;
}

/* the first crossing of the quintic q->c[j] in the step, by the engine's rules: 1 and
   *tau (s) if there is one, else 0 */
static int sc_quintic_crossing(const sc_quintics* q, int j, int armed, double tol, double* tau) {
  const double* c = q->c[j];
  double h = q->h;
  SeStep step = {sc_quintic_guard, (void*) q, h, tol};
  SeBracket bracket;
  if (se_bracket(&step, j, c[0], c[1] / h, sc_poly(c, 1.0), sc_dpoly(c, 1.0) / h, armed, &bracket) != 1) return 0;
  *tau = h * sc_poly_root(c, bracket.a / h, bracket.b / h, tol / h);
  return 1;
}

typedef struct {
  double* landing;   /* t, x, y, z */
  double* apex;      /* t, x, y, z */
  double* rest;      /* t, x, y, z */
  int* counts;       /* SA_N_KINDS */
  double* final_state; /* t, 9 states */
  int* final_phase;
  int* status;
  double* samples;   /* n_grid x 9 or NULL */
  int* sample_phase; /* n_grid or NULL */
  const double* planes; /* n_planes x (n_x, n_z, d) */
  double* crossings; /* n_planes x (t, x, y, z) */
  int n_planes;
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

static void sc_count(sc_out* o, int kind, double t, const double* x) {
  o->counts[kind] += 1;
  if (kind == SA_KIND_TOUCHDOWN) sc_record(o->landing, t, x);
  else if (kind == SA_KIND_APEX) sc_record(o->apex, t, x);
  else if (kind == SA_KIND_REST) sc_record(o->rest, t, x);
}

typedef struct {
  int phase;
  double t, h;
  const double *x0, *x1, *f0, *p;
  sc_jetv *j0, *j1;
  int *have0, *have1;
  double* w;
} sc_dense_span;

static void sc_need_jets(const sc_dense_span* d) {
  if (!*d->have0) { sc_jet(d->phase, d->t, d->x0, d->p, d->j0->f, d->j0->fd, d->j0->g, d->j0->r, d->j0->q, d->w); *d->have0 = 1; }
  if (!*d->have1) { sc_jet(d->phase, d->t + d->h, d->x1, d->p, d->j1->f, d->j1->fd, d->j1->g, d->j1->r, d->j1->q, d->w); *d->have1 = 1; }
}

/* the first crossing of guard j in a dense phase's step located on the Runge-Kutta
   step itself: 1 and *tau (s) if there is one, else 0. Kept out of line: the rare
   path, and sc_dense_events stays small enough to be inlined into the loop. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int sc_step_crossing(const sc_dense_span* d, int j, double g0, double r0, double g1, double r1, int armed,
                            double tol, double* tau) {
  sc_span span = {d->phase, d->t, d->x0, d->f0, d->p, d->w};
  SeStep step = {sc_step_guard, &span, d->h, tol};
  SeBracket bracket;
  return se_bracket(&step, j, g0, r0, g1, r1, armed, &bracket) == 1 && se_root(&step, j, bracket, tau) == 0;
}

/* events of a step in a dense phase whose guards in the mask cand may cross. Smooth
   guards (sa_guard_smooth) are located on the step's quintic; the others (a distance
   to a goal post, a max of slabs) on the Runge-Kutta step itself, as in the other
   phases, since a quintic through a kink is wrong between its ends. Returns the guard
   that ends the step (a switching one, or a rough one), or -1; *s_end is the fraction
   of the step taken and xe the state there. Smooth passive guards that cross before
   it are counted (*n_passive) and disarmed. */
static int sc_dense_events(const sc_dense_span* d, int ng, unsigned cand, const double* g0, const double* r0,
                           const double* g1, const double* r1, unsigned* disarmed, sc_out* o, int* n_passive,
                           double* s_end, double* xe) {
  const int* passive = sa_guard_passive[d->phase];
  const int* smooth = sa_guard_smooth[d->phase];
  double tol = se_time_tolerance(SA_EVENT_TOL, d->t), s_at[SA_MAX_GUARDS], tau;
  sc_quintics q;
  q.h = d->h;
  int fire = -1;
  *s_end = 1.0;
  *n_passive = 0;
  for (int j = 0; j < ng; ++j) {
    s_at[j] = -1.0;
    if (!((cand >> j) & 1u)) continue;
    int armed = se_armed(g0[j], *disarmed, j);
    if (smooth[j]) {
      sc_need_jets(d);
      sc_guard_quintic(d->j0, d->j1, j, d->h, q.c[j]);
      if (!sc_quintic_crossing(&q, j, armed, tol, &tau)) continue;
    } else if (!sc_step_crossing(d, j, g0[j], r0[j], g1[j], r1[j], armed, tol, &tau)) {
      continue;
    }
    s_at[j] = tau / d->h;
    if (!(passive[j] && smooth[j]) && (fire < 0 || s_at[j] < *s_end)) { fire = j; *s_end = s_at[j]; }
  }
  /* passive events before the one that ends the step, in time order; at each it is
     disarmed too (se_disarm_after) and a guard already <= 0 and not rising there
     fires at once (a ball that hops without rising above y = 0 lands at its apex) */
  double x[SC_NX], g[SA_MAX_GUARDS], r[SA_MAX_GUARDS], c[SC_MAX_KINKS], f[SC_NX];
  for (;;) {
    int j = -1;
    for (int i = 0; i < ng; ++i) {
      if (s_at[i] >= 0.0 && passive[i] && smooth[i] && (fire < 0 || s_at[i] < *s_end) && (j < 0 || s_at[i] < s_at[j])) j = i;
    }
    if (j < 0) break;
    double s_p = s_at[j], t_p = d->t + s_p * d->h;
    sc_dense_state(d->x0, d->j0, d->x1, d->j1, d->h, s_p, x);
    sc_count(o, sa_guard_kind[d->phase][j], t_p, x);
    *disarmed = se_disarm_after(j, 0, 1, *disarmed);
    *n_passive += 1;
    s_at[j] = -1.0;
    sc_guards(d->phase, t_p, x, d->p, g, r, d->w);
    int now = se_immediate(ng, g, r, *disarmed, sa_passive_mask[d->phase]);
    if (now >= 0) {
      *s_end = s_p;
      memcpy(xe, x, sizeof(x));
      return now;
    }
  }
  if (fire >= 0 && smooth[fire]) sc_dense_state(d->x0, d->j0, d->x1, d->j1, d->h, *s_end, xe);
  else if (fire >= 0) sc_advance(d->phase, d->t, d->x0, d->p, *s_end * d->h, d->f0, xe, g, r, c, f, d->w);
  return fire;
}

/* first crossings of the planes on a segment (t, x) -> (t + h, xb) of one phase */
static void sc_planes(sc_out* o, int phase, double t, const double* x, double h, const double* xb,
                      const double* p, double* w) {
  sc_jetv ja, jb;
  int have = 0;
  for (int k = 0; k < o->n_planes; ++k) {
    double* slot = o->crossings + 4 * k;
    if (slot[0] == slot[0]) continue;
    const double* pl = o->planes + 3 * k;
    double qa = pl[0] * x[0] + pl[1] * x[2] - pl[2], qb = pl[0] * xb[0] + pl[1] * xb[2] - pl[2];
    if (!(qa < 0.0 && qb >= 0.0)) continue;
    if (!have) {
      sc_jet(phase, t, x, p, ja.f, ja.fd, ja.g, ja.r, ja.q, w);
      sc_jet(phase, t + h, xb, p, jb.f, jb.fd, jb.g, jb.r, jb.q, w);
      have = 1;
    }
    sc_quintics plane;
    double cz[6], tau = h, *c = plane.c[0];
    /* -q on the quintic of x and z: positive before the plane, <= 0 on or past it */
    sc_quintic(x[0], h * ja.f[0], h * h * ja.fd[0], xb[0], h * jb.f[0], h * h * jb.fd[0], c);
    sc_quintic(x[2], h * ja.f[2], h * h * ja.fd[2], xb[2], h * jb.f[2], h * h * jb.fd[2], cz);
    for (int i = 0; i < 6; ++i) c[i] = -(pl[0] * c[i] + pl[1] * cz[i]);
    c[0] += pl[2];
    plane.h = h;
    if (h > 0.0) sc_quintic_crossing(&plane, 0, 1, se_time_tolerance(SA_EVENT_TOL, t), &tau);
    double s = h > 0.0 ? tau / h : 1.0;
    double xs[SC_NX];
    sc_dense_state(x, &ja, xb, &jb, h, s, xs);
    slot[0] = t + s * h; slot[1] = xs[0]; slot[2] = xs[1]; slot[3] = xs[2];
  }
}

/* ---- one kick's event loop, in resumable pieces ---- */

typedef struct {
  const double *x0, *p, *h_max, *planes;
  const int* phase0;
  long p_stride, plane_stride;
  double t_end, dt, max_step_rate; /* max_step_rate: most steps per simulated second (1/s) */
  int n_grid, max_events, n_planes;
  double *landing, *apex, *rest, *final_state, *samples, *crossings;
  int *counts, *final_phase, *status, *sample_phase;
} sc_args;

typedef struct {
  const sc_args* a;
  const double* p;
  sc_out o;
  double t, t_next, next_grid;
  double x[SC_NX], xe[SC_NX];
  double g0[SA_MAX_GUARDS], r0[SA_MAX_GUARDS];
  double c0[SC_MAX_KINKS]; /* kink functions at the step start */
  double c_prev[SC_MAX_KINKS], h_prev; /* ... at the start of the step before it, and its length (s) */
  double widths[SC_MAX_KINKS]; /* of the phase's kinks (codegen.kink_widths; 0: a sharp kink) */
  double f0[SC_NX];        /* the right-hand side at the step start */
  double h_cut;            /* > 0: the next step is cut to this length (s) at a kink */
  double refine_h, refine_b; /* the step a first cut came from: its length (s), the kink's value at its end */
  int refine;              /* > 0: the next step is a first cut at kink refine - 1 */
  double near_h;           /* the step near a kink of some width (s) */
  int near_pending, near_left; /* a cut at such a kink is planned; steps of near_h left after it */
  int phase, grid_index, n_events, fresh, done, cur, have[2], kink_hold, n_short, have_prev;
  long n_steps;
  unsigned disarmed;
  unsigned long long kink_off; /* kink values not looked at for kink_hold more steps */
  sc_jetv jets[2]; /* jets[cur] belongs to the step start */
  double w[SC_SZ_W];
} sc_kick;

static void sc_load(sc_kick* k, const sc_args* a, long i) {
  k->a = a;
  k->p = a->p + a->p_stride * i;
  sc_out o = {a->landing + 4 * i, a->apex + 4 * i, a->rest + 4 * i, a->counts + SA_N_KINDS * i,
              a->final_state + (SC_NX + 1) * i, a->final_phase + i, a->status + i,
              a->samples ? a->samples + (size_t) i * a->n_grid * SC_NX : 0,
              a->sample_phase ? a->sample_phase + (size_t) i * a->n_grid : 0,
              a->planes + a->plane_stride * i, a->crossings + (size_t) 4 * a->n_planes * i, a->n_planes};
  k->o = o;
  for (int j = 0; j < 4; ++j) o.landing[j] = o.apex[j] = o.rest[j] = NAN;
  for (int j = 0; j < 4 * o.n_planes; ++j) o.crossings[j] = NAN;
  memset(o.counts, 0, SA_N_KINDS * sizeof(int));
  *o.status = SC_OK;
  memcpy(k->x, a->x0 + SC_NX * i, sizeof(k->x));
  k->phase = a->phase0[i];
  k->t = 0.0;
  k->grid_index = 1;
  k->n_events = 0;
  k->n_steps = 0;
  k->n_short = 0;
  k->fresh = 1;
  k->done = 0;
  k->cur = 0;
  k->have[0] = k->have[1] = 0;
  k->disarmed = 0u;
  k->h_cut = 0.0;
  k->kink_off = 0ull;
  k->kink_hold = 0;
  k->refine = 0;
  k->have_prev = 0;
  k->near_pending = k->near_left = 0;
  sc_sample(&k->o, a->n_grid, 0, k->x, k->phase);
}

static void sc_end(sc_kick* k, int status) {
  if (status != SC_OK) *k->o.status = status;
  k->o.final_state[0] = k->t;
  memcpy(k->o.final_state + 1, k->x, sizeof(k->x));
  *k->o.final_phase = k->phase;
  k->done = 1;
}

/* fire guard j at t_fire with the state k->xe */
static void sc_fire(sc_kick* k, int j, double t_fire) {
  double xp[SC_NX];
  int phase = k->phase;
  int code = sc_reset(phase, j, t_fire, k->xe, k->p, xp, k->w);
  int known = code >= 0 && code < SA_N_PHASES;
  int kind = (known && code != phase && sa_entry_kind[code] >= 0) ? sa_entry_kind[code] : sa_guard_kind[phase][j];
  sc_count(&k->o, kind, t_fire, k->xe);
  k->t = t_fire;
  k->fresh = 1;
  int status = ++k->n_events > k->a->max_events ? SC_RUNAWAY : (code != SA_STOP && !known) ? SC_BAD_RESET : SC_OK;
  if (status != SC_OK || code == SA_STOP) {
    memcpy(k->x, k->xe, sizeof(k->x));
    sc_end(k, status);
    return;
  }
  k->disarmed = se_disarm_after(j, sa_guard_switching[phase][j], code == phase, k->disarmed);
  k->phase = code;
  memcpy(k->x, xp, sizeof(k->x));
}

/* the next step: returns 1 if the step (t, t_next] is to be advanced, 0 if an
   event fired at once or the kick ended */
static int sc_plan(sc_kick* k) {
  const sc_args* a = k->a;
  if (!(k->t < a->t_end && k->phase != SA_PHASE_REST)) { sc_end(k, SC_OK); return 0; }
  int phase = k->phase, ng = sa_n_guards[phase], dense = sc_dense[phase];
  if (k->fresh) {
    k->fresh = 0;
    k->have[k->cur] = 0;
    sc_guards(phase, k->t, k->x, k->p, k->g0, k->r0, k->w);
    sc_rhs(phase, k->t, k->x, k->p, k->f0, k->w);
    if (sc_n_kinks[phase]) {
      sc_kinks(phase, k->t, k->x, k->p, k->c0, k->w);
      memset(k->widths, 0, sizeof(k->widths));
      sc_widths(phase, k->t, k->x, k->p, k->widths, k->w);
    }
    k->h_cut = 0.0;
    k->kink_off = 0ull;
    k->kink_hold = 0;
    k->refine = 0;
    k->have_prev = 0;
    k->near_pending = k->near_left = 0;
    int now = se_immediate(ng, k->g0, k->r0, k->disarmed, sa_passive_mask[phase]);
    if (now >= 0) {
      memcpy(k->xe, k->x, sizeof(k->x));
      sc_fire(k, now, k->t);
      return 0;
    }
  }
  double t = k->t, t_next = t + (k->h_cut > 0.0 ? fmin(k->h_cut, a->h_max[phase]) : a->h_max[phase]);
  k->next_grid = INFINITY;
  if (a->dt > 0.0) {
    k->next_grid = k->grid_index * a->dt;
    while (k->next_grid <= t + 1e-12 * fmax(1.0, t)) { ++k->grid_index; k->next_grid = k->grid_index * a->dt; }
    if (k->next_grid < t_next) t_next = k->next_grid;
  }
  for (int j = 0; j < ng; ++j) {
    /* a smooth passive guard is located on the dense output, never stepped over */
    if (dense && sa_guard_passive[phase][j] && sa_guard_smooth[phase][j]) continue;
    if (se_armed(k->g0[j], k->disarmed, j) && k->r0[j] < 0.0) {
      double reach = t + SC_GUARD_REACH * k->g0[j] / -k->r0[j];
      if (reach < t_next) t_next = reach;
    }
  }
  k->t_next = a->t_end < t_next ? a->t_end : t_next;
  /* no progress: more steps than max_step_rate per simulated second (counted from 1 s), or
     SC_MAX_SHORT_STEPS in a row no longer than the event time tolerance */
  k->n_short = k->t_next - t <= se_time_tolerance(SA_EVENT_TOL, t) ? k->n_short + 1 : 0;
  if (++k->n_steps > a->max_step_rate * (t + 1.0) || k->n_short > SC_MAX_SHORT_STEPS) { sc_end(k, SC_STALLED); return 0; }
  return 1;
}

/* a turn (a norm's least value in a step) whose singularity lies within h at a fraction
   s of the step: the norm's argument a, its rate a' going from r0 < 0 to r1 >= 0, about a
   parabola with a'' = (r1 - r0) / h, least a_min = a0 - r0^2 / (2 a''), the singularity at
   a time distance sqrt(2 a_min / a'') from the least value (codegen.norm_turns) */
static int sc_turn_matters(double r0, double r1, double a0, double h) {
  if (!(r0 < 0.0 && r1 >= 0.0)) return 0;
  double curvature = (r1 - r0) / h;
  return 2.0 * (a0 - r0 * r0 / (2.0 * curvature)) < curvature * h * h;
}

/* the zero of a kink on the parabola through its values a at 0, m at h and b at H > h
   (a and b of opposite signs), in the bracket where it changes sign: the length (s) of
   a second cut, or 0 if the parabola gives none there */
static double sc_kink_refined(double a, double m, double b, double h, double H) {
  double lo = 0.0, hi = h, f_lo = a;
  if ((m < 0.0) == (a < 0.0)) { lo = h; hi = H; f_lo = m; }
  double d1 = (m - a) / h, d2 = ((b - m) / (H - h) - d1) / H;
  double s = lo + f_lo * (hi - lo) / (f_lo - ((m < 0.0) == (a < 0.0) ? b : m)); /* the secant in the bracket */
  for (int it = 0; it < 4; ++it) { /* Newton on the parabola a + d1 s + d2 s (s - h) */
    double value = a + s * (d1 + d2 * (s - h)), slope = d1 + d2 * (2.0 * s - h);
    if (slope == 0.0) break;
    s -= value / slope;
  }
  return (s > lo && s < hi) ? s : 0.0;
}

/* the zero in (0, 1) of a kink that goes from a at the step start to b at its end, as a
   fraction of the step h: on the parabola through its value at the start of the step
   before (length h_prev; prev > 0 if there is one, the kink's sign the same there) and the
   two ends, else the linear estimate; *refined: the parabola's */
static double sc_kink_zero(double c_prev, double a, double b, double h_prev, double h, int prev, int* refined) {
  double s = a / (a - b);
  *refined = 0;
  if (prev && (c_prev < 0.0) == (a < 0.0)) {
    double along = sc_kink_refined(c_prev, a, b, h_prev, h_prev + h);
    if (along > h_prev) { s = (along - h_prev) / h; *refined = 1; }
  }
  return s;
}

/* the step (t, t + h] cut at the first kink that changes sign over it, or turn that
   matters (sc_turn_matters): its length (s), or 0 if none does (far enough from the
   ends, SC_KINK_MARGIN); *which is that kink (a turn by its rate's index), *refined
   whether the cut is on a parabola (sc_kink_zero) */
static double sc_kink_cut(const sc_kick* k, const double* c1, double h, int* which, int* refined) {
  double cut = 0.0;
  int n_turns = sc_n_turns[k->phase], n_sharp = sc_n_kinks[k->phase] - 2 * n_turns;
  for (int j = 0; j < n_sharp + n_turns; ++j) {
    int i = j < n_sharp ? j : n_sharp + 2 * (j - n_sharp), on_parabola = 0;
    double a = k->c0[i], b = c1[i];
    if ((k->kink_off >> i) & 1ull) continue;
    if (j < n_sharp ? (a < 0.0) == (b < 0.0) : !sc_turn_matters(a, b, k->c0[i + 1], h)) continue;
    double s = j < n_sharp ? sc_kink_zero(k->c_prev[i], a, b, k->h_prev, h, k->have_prev, &on_parabola) : a / (a - b);
    if (s > SC_KINK_MARGIN && s < 1.0 - SC_KINK_MARGIN && (cut == 0.0 || s * h < cut)) {
      cut = s * h;
      *which = i;
      *refined = on_parabola;
    }
  }
  return cut;
}

/* finish the planned step from its end state x1, guard values and rates g1, r1, kink
   functions c1 and right-hand side f1 */
static void sc_complete(sc_kick* k, const double* x1, const double* g1, const double* r1, const double* c1,
                        const double* f1) {
  int phase = k->phase, ng = sa_n_guards[phase], fire;
  double h = k->t_next - k->t, s_end = 1.0;
  k->have[1 - k->cur] = 0;
  if (sc_n_kinks[phase] && k->refine > 0) {
    /* a first cut: its end and the step it came from give the kink's parabola, and the
       step is taken once more to its zero (the local error of a step across a kink at a
       distance e from its end is of order e^3 to e^4) */
    int j = k->refine - 1;
    k->refine = 0;
    double cut = sc_kink_refined(k->c0[j], c1[j], k->refine_b, h, k->refine_h);
    if (cut > 0.0 && fabs(cut - h) > SC_KINK_MARGIN * h) { k->h_cut = cut; return; }
  } else if (sc_n_kinks[phase]) {
    int j = 0, refined = 0;
    double cut = sc_kink_cut(k, c1, h, &j, &refined);
    double width = j < sc_n_kinks[phase] - 2 * sc_n_turns[phase] ? k->widths[j] : 0.0;
    if (cut > 0.0 && width > 0.0) { /* a transition: stop short of it, then cross it in short steps */
      double near = SC_NEAR_WIDTHS * width * h / fabs(c1[j] - k->c0[j]);
      if (cut > 1.5 * near) { k->h_cut = cut - near; return; }
      k->near_h = near;
      k->near_pending = 1;
    }
    if (cut > 0.0) { /* taken again, shorter: this step is dropped */
      k->h_cut = cut;
      k->kink_off = 1ull << j;
      k->kink_hold = 2;
      k->refine = refined ? 0 : j + 1;
      k->refine_h = h;
      k->refine_b = c1[j];
      return;
    }
  }
  unsigned cand = se_candidates(ng, k->g0, k->r0, g1, r1, k->disarmed);
  if (!cand) {
    fire = -1;
  } else if (sc_dense[phase]) {
    sc_dense_span span = {phase, k->t, h, k->x, x1, k->f0, k->p, &k->jets[k->cur], &k->jets[1 - k->cur],
                          &k->have[k->cur], &k->have[1 - k->cur], k->w};
    int n_passive = 0;
    fire = sc_dense_events(&span, ng, cand, k->g0, k->r0, g1, r1, &k->disarmed, &k->o, &n_passive, &s_end, k->xe);
    k->n_events += n_passive;
    if (k->n_events > k->a->max_events) { sc_end(k, SC_RUNAWAY); return; }
  } else {
    sc_span span = {phase, k->t, k->x, k->f0, k->p, k->w};
    SeStep step = {sc_step_guard, &span, h, se_time_tolerance(SA_EVENT_TOL, k->t)};
    double tau = 0.0, g[SA_MAX_GUARDS], r[SA_MAX_GUARDS], c[SC_MAX_KINKS], f[SC_NX];
    if (se_first_crossing(&step, ng, k->g0, k->r0, g1, r1, k->disarmed, &fire, &tau)) { sc_end(k, SC_NOT_FINITE); return; }
    if (fire >= 0) { /* the event's state: the Runge-Kutta step to it */
      s_end = tau / h;
      sc_advance(phase, k->t, k->x, k->p, tau, k->f0, k->xe, g, r, c, f, k->w);
    }
  }
  if (k->o.n_planes) sc_planes(&k->o, phase, k->t, k->x, s_end * h, fire >= 0 ? k->xe : x1, k->p, k->w);
  if (fire >= 0) { sc_fire(k, fire, k->t + s_end * h); return; }
  int finite = 1;
  for (int i = 0; i < SC_NX; ++i) finite &= isfinite(x1[i]);
  if (!finite) { sc_end(k, SC_NOT_FINITE); return; }
  k->disarmed = se_rearm(ng, g1, k->disarmed);
  k->t = k->t_next;
  memcpy(k->x, x1, sizeof(k->x));
  memcpy(k->g0, g1, ng * sizeof(double));
  memcpy(k->r0, r1, ng * sizeof(double));
  memcpy(k->c_prev, k->c0, sc_n_kinks[phase] * sizeof(double));
  memcpy(k->c0, c1, sc_n_kinks[phase] * sizeof(double));
  k->h_prev = h;
  k->have_prev = 1;
  memcpy(k->f0, f1, sizeof(k->f0));
  k->h_cut = 0.0;
  if (k->near_pending) { k->near_pending = 0; k->near_left = SC_NEAR_STEPS; } /* this step ended at it */
  else if (k->near_left > 0) --k->near_left;
  if (k->near_left > 0) k->h_cut = k->near_h;
  if (k->kink_hold > 0 && --k->kink_hold == 0) k->kink_off = 0ull;
  k->cur = 1 - k->cur;
  if (k->a->dt > 0.0 && fabs(k->t - k->next_grid) <= 1e-12 * fmax(1.0, k->t)) {
    sc_sample(&k->o, k->a->n_grid, k->grid_index, k->x, phase);
  }
}

/* one planned step advanced by the scalar generated code */
static void sc_step_scalar(sc_kick* k) {
  double x1[SC_NX], g1[SA_MAX_GUARDS], r1[SA_MAX_GUARDS], c1[SC_MAX_KINKS], f1[SC_NX];
  sc_advance(k->phase, k->t, k->x, k->p, k->t_next - k->t, k->f0, x1, g1, r1, c1, f1, k->w);
  sc_complete(k, x1, g1, r1, c1, f1);
}

#ifdef SC_LANES
/* kicks i0..i1-1, SC_LANES at a time: the kicks whose next step is in the same
   phase (one with a lane step, sc_laned) are advanced together by one
   vectorised lane step, a lane whose kick is in a phase without one runs it by
   the scalar code, and a lane whose kick is done takes the next kick */
static void sc_run_block(const sc_args* a, long i0, long i1, sc_kick* lanes) {
  double T[SC_LANES], H[SC_LANES], X[SC_NX * SC_LANES], F[SC_NX * SC_LANES], P[SC_NP * SC_LANES];
  double X1[SC_NX * SC_LANES], G1[SA_MAX_GUARDS * SC_LANES], R1[SA_MAX_GUARDS * SC_LANES];
  double C1[SC_MAX_KINKS * SC_LANES], F1[SC_NX * SC_LANES];
  double x1[SC_NX], g1[SA_MAX_GUARDS], r1[SA_MAX_GUARDS], c1[SC_MAX_KINKS], f1[SC_NX];
  int live[SC_LANES] = {0};
  long next = i0;
  memset(X, 0, sizeof(X));
  memset(F, 0, sizeof(F));
  memset(P, 0, sizeof(P));
  for (;;) {
    unsigned ready = 0u;
    for (int l = 0; l < SC_LANES; ++l) {
      sc_kick* k = &lanes[l];
      for (;;) {
        if (!live[l] || k->done) {
          if (next >= i1) { live[l] = 0; break; }
          sc_load(k, a, next++);
          for (int i = 0; i < SC_NP; ++i) P[i * SC_LANES + l] = k->p[i];
          live[l] = 1;
        }
        if (!sc_plan(k)) continue;
        if (sc_laned[k->phase]) { ready |= 1u << l; break; }
        sc_step_scalar(k);
      }
    }
    if (!ready) return;
    while (ready) {
      int phase = lanes[__builtin_ctz(ready)].phase;
      unsigned group = 0u;
      for (int l = 0; l < SC_LANES; ++l) {
        if (((ready >> l) & 1u) && lanes[l].phase == phase) {
          group |= 1u << l;
          T[l] = lanes[l].t;
          H[l] = lanes[l].t_next - lanes[l].t;
          for (int i = 0; i < SC_NX; ++i) { X[i * SC_LANES + l] = lanes[l].x[i]; F[i * SC_LANES + l] = lanes[l].f0[i]; }
        } else {
          T[l] = 0.0;
          H[l] = 0.0;
        }
      }
      sc_lanes_adv(phase, T, X, P, H, F, X1, G1, R1, C1, F1);
      for (int l = 0; l < SC_LANES; ++l) {
        if (!((group >> l) & 1u)) continue;
        for (int i = 0; i < SC_NX; ++i) { x1[i] = X1[i * SC_LANES + l]; f1[i] = F1[i * SC_LANES + l]; }
        for (int j = 0; j < sa_n_guards[phase]; ++j) { g1[j] = G1[j * SC_LANES + l]; r1[j] = R1[j * SC_LANES + l]; }
        for (int j = 0; j < sc_n_kinks[phase]; ++j) c1[j] = C1[j * SC_LANES + l];
        sc_complete(&lanes[l], x1, g1, r1, c1, f1);
      }
      ready &= ~group;
    }
  }
}
#else
static void sc_run_block(const sc_args* a, long i0, long i1, sc_kick* kick) {
  for (long i = i0; i < i1; ++i) {
    sc_load(kick, a, i);
    while (!kick->done) if (sc_plan(kick)) sc_step_scalar(kick);
  }
}
#define SC_LANES 1
#endif

#define SC_BLOCK 64

SC_EXPORT int sc_batch(long n, const double* x0, const int* phase0, const double* p, long p_stride,
                                  const double* h_max, double t_end, double dt, double max_step_rate,
                                  int n_grid, int max_events,
                                  int n_threads, double* landing, double* apex, double* rest, int* counts,
                                  double* final_state, int* final_phase, int* status,
                                  double* samples, int* sample_phase,
                                  int n_planes, const double* planes, long plane_stride, double* crossings) {
  sc_args a = {x0, p, h_max, planes, phase0, p_stride, plane_stride, t_end, dt, max_step_rate, n_grid, max_events,
               n_planes, landing, apex, rest, final_state, samples, crossings, counts, final_phase, status, sample_phase};
  long n_blocks = (n + SC_BLOCK - 1) / SC_BLOCK;
#ifdef _OPENMP
  if (n_threads > 0) omp_set_num_threads(n_threads);
  #pragma omp parallel
#endif
  {
    sc_kick lanes[SC_LANES];
#ifdef _OPENMP
    #pragma omp for schedule(dynamic, 1)
#endif
    for (long b = 0; b < n_blocks; ++b) {
      long i0 = b * SC_BLOCK, i1 = i0 + SC_BLOCK < n ? i0 + SC_BLOCK : n;
      sc_run_block(&a, i0, i1, lanes);
    }
  }
  return 0;
}

/* the model's launch map for n kicks: kick (v0, theta, beta, spin) and position rows, each
   with its stride (0: one row for all), into x0 (n x 9), the effective parameters (n x SC_NP,
   or NULL if they are p's) and the phase codes (NaN: an impossible start) */
SC_EXPORT int sc_launch_batch(long n, const double* kicks, long kick_stride, const double* positions,
                              long position_stride, const double* p, long p_stride, double* x0, double* p_effective,
                              double* phase0, int n_threads) {
#ifdef _OPENMP
  if (n_threads > 0) omp_set_num_threads(n_threads);
  #pragma omp parallel
#endif
  {
    double w[SC_SZ_W], unused[SC_NP];
#ifdef _OPENMP
    #pragma omp for schedule(static)
#endif
    for (long i = 0; i < n; ++i) {
      const double* arg[3] = {kicks + kick_stride * i, positions + position_stride * i, p + p_stride * i};
      double* res[3] = {x0 + SC_NX * i, p_effective ? p_effective + SC_NP * i : unused, phase0 + i};
      sc_launch(arg, res, 0, w, 0);
    }
  }
  return 0;
}

SC_EXPORT int sc_n_params(void) { return SC_NP; }
