/* The co-simulation solver: Dormand-Prince 5(4) with dense output and event location.
 *
 * Adaptive steps (relative and absolute tolerance: the importer's, or SOLVER_TOL; at most the
 * phase's max step), and after every accepted step the guards of the phase
 * are checked with the rules of soccer_casadi/simulate.py:
 *   - an armed guard (positive at the step start, not disarmed) that is <= 0
 *     at the step end has crossed;
 *   - an armed guard that stayed positive but whose rate went from - to + has
 *     a minimum inside the step: it is located on the dense output, and if the
 *     guard dipped to <= 0 there the crossing before it is bracketed;
 *   - an unarmed guard that ends <= 0 after its rate went from + to - has a
 *     maximum inside the step; if that maximum is above zero, the crossing
 *     after it is bracketed.
 * The earliest bracket is closed by Illinois regula falsi on the dense output
 * to SOLVER_EVENT_TOL; the state at the event comes from one more DOPRI step
 * from the step start (fifth order), and the guard's reset is applied there.
 */
#ifndef SOCCER_SOLVER_H
#define SOCCER_SOLVER_H

#include "soccer_instance.h"

#define SOLVER_TOL 1e-10
#define SOLVER_MIN_TOL 1e-14
#define SOLVER_MAX_TOL 1e-2
#define SOLVER_EVENT_TOL 1e-13

/* Integrate from inst->s.t towards t_end; stops at t_end or just after the
 * first event, which it fires (s.fresh is then set). */
ScStatus solver_advance(SoccerInstance *inst, double t_end);

#endif
