"""C source of the batch kernel, generated from the symbolic hybrid model.

For every phase of a :class:`~soccer_casadi.model.hybrid.HybridModel` three kinds of
CasADi Functions are built from the phase's own ``rhs``, guards and resets and
turned into C by :class:`casadi.CodeGenerator`:

``sc_adv_<k>(t, x, p, h, f) -> (x_next, g, r, c, f_next)``
    One explicit Runge-Kutta step (order 6 by default) of length ``h`` from ``(t, x)`` whose
    first stage is the given right-hand side ``f`` there, the values ``g`` and rates ``r`` of
    every guard of the phase at the end, the values ``c`` of its kink functions there
    (:func:`kink_functions`), and the right-hand side at the end: the first stage of the
    next step (first same as last, one evaluation of seven stages saved).
``sc_rhs_<k>(t, x, p) -> f``
    The right-hand side at a state (the first stage after an event).
``sc_knk_<k>(t, x, p) -> c``
    The kink functions and norm turns at a state (:func:`step_kinks`).
``sc_wid_<k>(t, x, p) -> w``
    The widths of the kinks (:func:`kink_widths`; they depend on the parameters only).
``sc_grd_<k>(t, x, p) -> (g, r)``
    Guard values and rates at a state.
``sc_rst_<k>_<j>(t, x, p) -> (x_plus, next_phase)``
    The reset map of guard ``j``.
``sc_jet_<k>(t, x, p) -> (f, f_dot, g, r, q)``
    The state's first and second time derivatives along the flow and every
    guard's value, rate and second rate: the end data of the quintic Hermite
    interpolant of a step (its dense output).

``sc_launch(kick, position, p) -> (x0, p_effective, phase0)``
    The model's launch map (:class:`soccer_casadi.model.launch.LaunchMap`): the
    kernel's ``sc_launch_batch`` maps it over many kicks.

The hand-written event loop ``fmu/soccer_batch.c`` is included at the end of
the same translation unit, after small dispatch functions generated here, so
gcc inlines the model into the loop; the unit includes the model's generated
``soccer_automaton.h`` (:func:`soccer_casadi.model.automaton.automaton_header`)
for its phase and kind codes and guard tables, and the loop finds crossings
with the shared C event engine ``fmu/soccer_events.c``. A step ``h`` that ends
inside a guard's bracket is shortened by Newton iteration on the Runge-Kutta
step itself, so an event is located on the same polynomial the integration
follows. In the phases of :data:`DENSE_PHASES` (long steps, smooth dynamics)
events are instead located on the step's quintic Hermite interpolant (values,
first and second derivatives at both ends), without re-integrating; there a
*passive* guard (not switching, identity reset into the same phase: the apex)
is recorded without ending the step.

Kinks: a right-hand side built with ``if_else`` (a PCHIP table's segments) is only
piecewise smooth, and a Runge-Kutta step across a switch of a branch loses the order
of the method. In the phases of :data:`KINK_PHASES` the operands of every comparison
in the right-hand side that depends on the time or state give a kink function
a - b (for ``a < b``); a step over which one changes sign is cut at its linear
estimate of the crossing and taken again. The estimate is the zero of the parabola
through the kink's values at the two ends of the step and at the start of the step
before; at the first step of a phase it is linear, and then the end of the cut step
and the two ends of the step it came from give the parabola, and the step is cut once
more at its zero (the local error of a step with a kink at a distance delta from its end is
of order delta^3 to delta^4). A regularised norm sqrt(a) (the air-relative speed) is
not smooth where it vanishes; where its least value in a step is so small that its
singularity lies within the step, the step is cut at that turn in the same way
(:func:`norm_turns`). A kink smoothed over a width (the drag crisis's softplus:
:func:`kink_widths`) is a transition, not a kink, at a step's scale: the steps that
end at it and the two after it are only as long as it takes to cross 3 widths.
"""

from __future__ import annotations

import math

import casadi as ca

from soccer_casadi.model.automaton import HEADER_NAME, automaton_header
from soccer_casadi.model.components import Phase
from soccer_casadi.model.hybrid import NX, HybridModel, PhaseModel
from soccer_casadi.model.runge_kutta import RK6, Tableau, rk_step

#: Phases whose smooth guards (the automaton's ``smooth``) are located on the dense output of
#: the step. FLIGHT has smooth forces and long steps (0.4 s): the quintic Hermite interpolant of
#: a step is accurate to ~h^6 |x^(6)| / 46080, below 1e-9 m there. CONTACT and STICK take 32 and
#: 48 steps per spring period, (2 pi / 32)^6 / 46080 ~ 1e-9 of the oscillation: their lift-off
#: guards (the normal force, the height) are found there, and 32 kicks to rest stop within
#: the same 3.4e-4 m of simulate() as with every guard on the Runge-Kutta step; the rough
#: ones (the friction cone's, a max) stay on the step. ROLL's kink at zero speed is not smooth.
DENSE_PHASES = (Phase.FLIGHT, Phase.CONTACT, Phase.STICK)
#: Phases whose steps are cut at the switches of their right-hand side's branches (long
#: steps): FLIGHT. CONTACT and ROLL take short steps and keep their fixed ones.
KINK_PHASES = (Phase.FLIGHT,)
#: Operations with a kink where their operands' difference (or their operand) changes sign:
#: comparisons (the condition of an ``if_else``), max, min and abs.
_KINKED_BINARY = (ca.OP_LT, ca.OP_LE, ca.OP_FMAX, ca.OP_FMIN)
_KINKED_UNARY = (ca.OP_FABS,)


def _guard_outputs(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
    values = ca.vertcat(*[g.value(t, x, p) for g in pm.guards])
    rates = ca.vertcat(*[g.rate(t, x, p) for g in pm.guards])
    return ca.densify(values), ca.densify(rates)


def _along_flow(expression: ca.SX, t: ca.SX, x: ca.SX, f: ca.SX) -> ca.SX:
    """Time derivative of ``expression(t, x)`` along the flow x' = f."""
    return ca.densify(ca.jacobian(expression, t) + ca.jtimes(expression, x, f))


def jet_outputs(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> list[ca.SX]:
    """f, df/dt, and every guard's value, rate and second rate along the flow (symbolic)."""
    f = ca.densify(pm.rhs(t, x, p))
    values, rates = _guard_outputs(pm, t, x, p)
    return [f, _along_flow(f, t, x, f), values, rates, _along_flow(rates, t, x, f)]


def kink_functions(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> ca.SX:
    """The kink functions of a phase in :data:`KINK_PHASES` (empty for the others), symbolic.

    One entry a - b for every comparison ``a < b`` or ``a <= b`` and every
    ``fmax(a, b)`` and ``fmin(a, b)``, and a for every ``fabs(a)``, in the phase's
    right-hand side whose value can change along a trajectory (it depends on the
    time or the state): the branch of every ``if_else`` switches, and max, min and
    abs turn, where one changes sign. A smooth function written with them (the
    drag crisis's softplus, sharp over a C_d width of 0.002) is cut at the middle
    of its transition.
    """
    if pm.phase not in KINK_PHASES:
        return ca.SX(0, 1)
    rhs = ca.Function("rhs", [t, x, p], [pm.rhs(t, x, p)])
    kinks = _kinks_of(rhs, rhs.instructions_sx(), ca.vertcat(t, x))
    return ca.densify(ca.vertcat(*kinks)) if kinks else ca.SX(0, 1)


def _kinks_of(rhs: ca.Function, nodes: list[ca.SX], moving: ca.SX) -> list[ca.SX]:
    """The kink functions of a right-hand side Function and its instructions' values (:func:`kink_functions`)."""
    kinks = []
    for k in range(rhs.n_instructions()):
        op = rhs.instruction_id(k)
        if op in _KINKED_BINARY or op in _KINKED_UNARY:
            node = nodes[k]
            if ca.depends_on(node, moving):
                kink = node.dep(0) - node.dep(1) if op in _KINKED_BINARY else node.dep(0)
                if not any(ca.is_equal(kink, other, 2) for other in kinks):  # max(a, 0) and abs(a): one kink
                    kinks.append(kink)
    return kinks


def norm_turns(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> ca.SX:
    """The turns of the square roots of a phase in :data:`KINK_PHASES` (empty for the others), symbolic.

    A pair (a', a) for every distinct ``sqrt(a)`` in the phase's right-hand side
    whose argument depends on the time or the state, a' its rate along the flow.
    Such a root is a regularised norm (the air-relative speed sqrt(v_rel.v_rel +
    eps^2) of drag and spin decay, |w x v_rel| of the spin parameter): analytic
    while a > 0 and not smooth where the norm vanishes (-K |v| v at the apex of a
    vertical bounce). a' goes from negative to positive where the norm is least;
    if a is about parabolic there with a'' = 2 |da^(1/2)/dt|^2, the norm's
    singularity lies at a time distance sqrt(2 a_min / a'') from that minimum, and
    the kernel cuts a step at the turn when that distance is below the step.
    """
    if pm.phase not in KINK_PHASES:
        return ca.SX(0, 1)
    f = ca.densify(pm.rhs(t, x, p))
    rhs = ca.Function("rhs", [t, x, p], [f])
    nodes = rhs.instructions_sx()
    moving = ca.vertcat(t, x)
    arguments = []
    for k in range(rhs.n_instructions()):
        if rhs.instruction_id(k) == ca.OP_SQRT and ca.depends_on(nodes[k], moving):
            argument = nodes[k].dep(0)
            if not any(ca.is_equal(argument, other, 8) for other in arguments):
                arguments.append(argument)
    pairs = [entry for argument in arguments for entry in (_along_flow(argument, t, x, f), argument)]
    return ca.densify(ca.vertcat(*pairs)) if pairs else ca.SX(0, 1)


def _with_replaced(function: ca.Function, replaced: int, z: ca.SX, inputs: list[ca.SX]) -> list[ca.SX]:
    """Every instruction's value of an SX ``function`` rebuilt on ``inputs`` with the value of
    instruction ``replaced`` taken to be ``z`` (by instruction; outputs are not kept)."""
    work: dict[int, ca.SX] = {}
    values = []
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        inputs_k, outputs_k = function.instruction_input(k), function.instruction_output(k)
        value = ca.SX(0)
        if op == ca.OP_INPUT:
            value = inputs[inputs_k[0]].nz[inputs_k[1]]
        elif op == ca.OP_CONST:
            value = ca.SX(function.instruction_constant(k))
        elif op != ca.OP_OUTPUT:
            operands = [work[i] for i in inputs_k]
            value = ca.SX.binary(op, *operands) if len(operands) == 2 else ca.SX.unary(op, operands[0])
        if k == replaced:
            value = z
        if op != ca.OP_OUTPUT:
            work[outputs_k[0]] = value
        values.append(value)
    return values


def kink_widths(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> ca.SX:
    """The width of each kink of :func:`kink_functions` (same order, symbolic; 0 for a sharp one).

    A kink a smoothed by an exponential of |a| (the crisis's softplus max(a, 0) + w ln(1 +
    exp(-|a| / w))) is not a kink at a step's scale but a transition over |a| of a few w: its
    width is 1 / |d e / d|a|| of the exponent e, the widest if several; a cut step does not
    make the transition smooth, and the kernel takes short steps through it.
    """
    if pm.phase not in KINK_PHASES:
        return ca.SX(0, 1)
    rhs = ca.Function("rhs", [t, x, p], [pm.rhs(t, x, p)])
    nodes = rhs.instructions_sx()
    moving = ca.vertcat(t, x)
    kinks = _kinks_of(rhs, nodes, moving)
    z = ca.SX.sym("z")
    widths = []
    for j in range(len(kinks)):
        width = ca.SX(0)
        for k in range(rhs.n_instructions()):
            if rhs.instruction_id(k) != ca.OP_FABS or not ca.is_equal(nodes[k].dep(0), kinks[j], 2):
                continue
            values = _with_replaced(rhs, k, z, [t, x, p])
            for m in range(k + 1, rhs.n_instructions()):
                if rhs.instruction_id(m) == ca.OP_EXP:
                    slope = ca.jacobian(values[m].dep(0), z)
                    if not slope.is_zero() and not ca.depends_on(slope, ca.vertcat(moving, z)):
                        width = ca.fmax(width, 1 / ca.fabs(slope))
        widths.append(width)
    return ca.densify(ca.vertcat(*widths)) if widths else ca.SX(0, 1)


def step_kinks(pm: PhaseModel, t: ca.SX, x: ca.SX, p: ca.SX) -> ca.SX:
    """The kink functions (:func:`kink_functions`) then the pairs of :func:`norm_turns`: what a step is cut at."""
    return ca.vertcat(kink_functions(pm, t, x, p), norm_turns(pm, t, x, p))


#: Common subexpressions (parameter groups, the speed shared by drag and spin
#: decay, stage-invariant terms) are computed once: ~25 % fewer operations per step.
FUNCTION_OPTIONS = {"cse": True}


#: Index of the first reset in :func:`phase_functions`' list (advance, guards, jet, kinks, rhs, widths, then resets).
RESETS_FROM = 6


def phase_functions(model: HybridModel, pm: PhaseModel, tableau: Tableau) -> list[ca.Function]:
    """The advance, guard, jet, kink, rhs, width and reset Functions of one phase (names as in the module docstring)."""
    t = ca.SX.sym("t")
    h = ca.SX.sym("h")
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", model.p.numel())
    k = int(pm.phase)
    f0 = ca.SX.sym("f", NX)
    stages = []

    def stage(ts: ca.SX, xs: ca.SX) -> ca.SX:  # the first stage, at (t, x), is given
        stages.append(ts)
        return f0 if len(stages) == 1 else pm.rhs(ts, xs, p)

    x_next = rk_step(stage, t, x, h, tableau)
    g_next, r_next = _guard_outputs(pm, t + h, x_next, p)
    kinks = step_kinks(pm, t, x, p)
    c_next = ca.substitute(kinks, ca.vertcat(t, x), ca.vertcat(t + h, x_next)) if kinks.numel() else kinks
    f_next = ca.densify(pm.rhs(t + h, x_next, p))
    functions = [
        ca.Function(f"sc_adv_{k}", [t, x, p, h, f0], [ca.densify(x_next), g_next, r_next, c_next, f_next],
                    FUNCTION_OPTIONS),
        ca.Function(f"sc_grd_{k}", [t, x, p], list(_guard_outputs(pm, t, x, p)), FUNCTION_OPTIONS),
        ca.Function(f"sc_jet_{k}", [t, x, p], jet_outputs(pm, t, x, p), FUNCTION_OPTIONS),
        ca.Function(f"sc_knk_{k}", [t, x, p], [kinks], FUNCTION_OPTIONS),
        ca.Function(f"sc_rhs_{k}", [t, x, p], [ca.densify(pm.rhs(t, x, p))], FUNCTION_OPTIONS),
        ca.Function(f"sc_wid_{k}", [t, x, p], [kink_widths(pm, t, x, p)], FUNCTION_OPTIONS),
    ]
    for j, guard in enumerate(pm.guards):
        x_plus, code = guard.reset(t, x, p)
        functions.append(
            ca.Function(f"sc_rst_{k}_{j}", [t, x, p], [ca.densify(x_plus), ca.densify(code)], FUNCTION_OPTIONS)
        )
    return functions


#: Kicks advanced side by side by one lane step (:func:`lane_source`): one AVX2
#: vector of doubles. Measured here (AMD EPYC, znver1, kick to touchdown, per
#: CPU second): 4 lanes 710k kicks/s, 8 lanes 690k, 16 lanes 662k, scalar 442k.
LANES = 4

#: C forms of operations that ``casadi.print_operator`` writes as CasADi helpers,
#: or in a form gcc cannot vectorise (the short-circuit && and || are control flow).
_C_FORMS = {
    ca.OP_SQ: "({0}*{0})", ca.OP_TWICE: "(2.*{0})", ca.OP_SIGN: "(({0})>0 ? 1. : (({0})<0 ? -1. : 0.))",
    ca.OP_AND: "(double)((({0})!=0) & (({1})!=0))", ca.OP_OR: "(double)((({0})!=0) | (({1})!=0))",
}
#: glibc's vector math library (libmvec, linked by :mod:`soccer_casadi.batch.build` on
#: x86-64 Linux) has 4-lane exp, log, pow, sin and cos; declared ``simd`` here, gcc calls
#: them in the lane steps instead of four scalar calls (glibc declares them so only under
#: -ffast-math, which the kernel is not compiled with). They keep IEEE special values and
#: are accurate to 4 ulp (the scalar libm to 1).
_VECTOR_MATH = "#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__GLIBC__) && defined(_OPENMP)\n" + "".join(
    f"#pragma omp declare simd notinbranch\nextern double {name}({args});\n"
    for name, args in (("exp", "double"), ("log", "double"), ("pow", "double, double"), ("sin", "double"), ("cos", "double"))
) + "#endif\n"
#: gcc vectorises fmax/fmin (as maxpd/minpd) only under finite-math-only, and
#: cannot if-convert a loop of a dozen selects instead (CONTACT's step); nor a loop
#: of selects between values it would compute only on one side (a table's segments,
#: C_L(S)) unless floating-point operations may be computed where they are not used
#: (no-trapping-math: the kernel never enables FP traps, and no result changes). The
#: lane steps are compiled so; they test nothing for NaN, and a kick whose state
#: stops being finite is still caught by the event loop, compiled without them.
_LANE_PRAGMAS = (
    "#if defined(__GNUC__) && !defined(__clang__)\n#pragma GCC push_options\n"
    "#pragma GCC optimize (\"finite-math-only\", \"no-trapping-math\")\n#endif\n" + _VECTOR_MATH,
    "#if defined(__GNUC__) && !defined(__clang__)\n#pragma GCC pop_options\n#endif\n",
)
#: Operations a lane step may contain: arithmetic, comparisons, logic, select and
#: the math functions that gcc vectorises (or at least compiles) inside ``omp simd``.
_LANE_OPS = {
    ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQRT, ca.OP_SQ, ca.OP_TWICE, ca.OP_INV,
    ca.OP_FABS, ca.OP_FMIN, ca.OP_FMAX, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
    ca.OP_IF_ELSE_ZERO, ca.OP_SIGN, ca.OP_COPYSIGN, ca.OP_EXP, ca.OP_LOG, ca.OP_POW, ca.OP_SIN, ca.OP_COS,
    ca.OP_TANH, ca.OP_ATAN2, ca.OP_FLOOR, ca.OP_CEIL,
}


def _operation(op: int, operands: list[str]) -> str:
    if op in _C_FORMS:
        return _C_FORMS[op].format(*operands)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    node = ca.SX.binary(op, a, b) if len(operands) == 2 else ca.SX.unary(op, a)
    return ca.print_operator(node, operands)


def _shared_divisors(function: ca.Function) -> dict[int, int]:
    """Instruction -> count, for every value that divides two or more others in ``function``.

    A value is named by the instruction that computes it (CasADi reuses work
    registers); its divisions become products with one reciprocal (a division
    costs several multiplications: the C_L(S)/S table divides by S five times per
    evaluation, every force by the mass).
    """
    writer: dict[int, int] = {}
    uses: dict[int, int] = {}
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        if op == ca.OP_DIV:
            value = writer[function.instruction_input(k)[1]]
            uses[value] = uses.get(value, 0) + 1
        if op != ca.OP_OUTPUT:
            writer[function.instruction_output(k)[0]] = k
    return {value: count for value, count in uses.items() if count >= 2}


def lane_source(function: ca.Function, name: str) -> str | None:
    """C of ``function`` applied to :data:`LANES` argument sets at once, or ``None`` if it cannot be.

    Arguments and results are lane-major arrays (element ``i`` of lane ``l``
    at ``[i * LANES + l]``); the body is the Function's own SX algorithm in
    one ``omp simd`` loop over the lanes, so the compiler vectorises across
    kicks. A value that divides several others is inverted once and the
    divisions become products (:func:`_shared_divisors`; equal to rounding).
    ``None`` if the algorithm has an operation outside the lane set.
    """
    arguments = [f"const double* restrict i{k}" for k in range(function.n_in())]
    results = [f"double* restrict o{k}" for k in range(function.n_out())]
    shared = _shared_divisors(function)
    writer: dict[int, int] = {}
    body = []
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        inputs, outputs = function.instruction_input(k), function.instruction_output(k)
        if op == ca.OP_INPUT:
            body.append(f"w{outputs[0]} = i{inputs[0]}[{inputs[1]} * SC_LANES + l];")
        elif op == ca.OP_OUTPUT:
            body.append(f"o{outputs[0]}[{outputs[1]} * SC_LANES + l] = w{inputs[0]};")
            continue
        elif op == ca.OP_CONST:
            value = function.instruction_constant(k)
            literal = repr(value) if math.isfinite(value) else "NAN" if math.isnan(value) else f"{math.copysign(1, value):+.0f} * INFINITY"
            body.append(f"w{outputs[0]} = {literal};")
        elif op == ca.OP_DIV and writer[inputs[1]] in shared:
            body.append(f"w{outputs[0]} = w{inputs[0]} * q{writer[inputs[1]]};")
        elif op in _LANE_OPS:
            body.append(f"w{outputs[0]} = {_operation(op, [f'w{i}' for i in inputs])};")
        else:
            return None
        writer[outputs[0]] = k
        if k in shared:
            body.append(f"const double q{k} = 1. / w{outputs[0]};")
    work = ", ".join(f"w{i}" for i in range(max(function.sz_w(), 1)))
    return "\n".join(
        [f"static void {name}({', '.join(arguments + results)}) {{",
         "  #pragma omp simd",
         "  for (int l = 0; l < SC_LANES; ++l) {",
         f"    double {work};"]
        + [f"    {line}" for line in body]
        + ["  }", "}"]
    ) + "\n"


def _lanes(functions: dict[Phase, list[ca.Function]]) -> str:
    """Lane steps of every phase whose step allows them, the table ``sc_laned`` and ``sc_lanes_adv``."""
    sources, laned = [], set()
    for phase, phase_set in functions.items():
        source = lane_source(phase_set[0], f"sc_lanes_adv_{int(phase)}")
        if source is not None:
            sources.append(source)
            laned.add(phase)
    if not laned:
        return ""
    lines = [f"#define SC_LANES {LANES}", _LANE_PRAGMAS[0], *sources, _LANE_PRAGMAS[1],
             "static const int sc_laned[SA_N_PHASES] = {" + ", ".join(str(int(ph in laned)) for ph in Phase) + "};",
             "static void sc_lanes_adv(int phase, const double* t, const double* x, const double* p, const double* h,",
             "                         const double* f, double* xn, double* g, double* r, double* c, double* fn) {",
             "  switch (phase) {"]
    lines += [f"    case {int(ph)}: sc_lanes_adv_{int(ph)}(t, x, p, h, f, xn, g, r, c, fn); break;" for ph in sorted(laned)]
    lines += ["    default: break;", "  }", "}"]
    return "\n".join(lines) + "\n"


def _dispatch(model: HybridModel, functions: dict[Phase, list[ca.Function]]) -> str:
    """C switch functions that route a phase code to its generated Functions, and the tables ``sc_dense``, ``sc_n_kinks``, ``sc_n_turns``."""
    width = model.automaton.max_guards
    n_kinks = {phase: phase_set[3].nnz_out(0) for phase, phase_set in functions.items()}
    n_turns = {phase: norm_turns(model.phases[phase], model.t, model.x, model.p).numel() // 2 for phase in functions}
    lines = [
        f"#define SC_NP {model.p.numel()}",
        f"#define SC_MAX_KINKS {max([1, *n_kinks.values()])}",
        "static const int sc_dense[SA_N_PHASES] = {" + ", ".join(
            str(int(ph in DENSE_PHASES and ph in model.phases)) for ph in Phase) + "};",
        "static const int sc_n_kinks[SA_N_PHASES] = {" + ", ".join(str(n_kinks.get(ph, 0)) for ph in Phase) + "};",
        "static const int sc_n_turns[SA_N_PHASES] = {" + ", ".join(str(n_turns.get(ph, 0)) for ph in Phase) + "};",
    ]
    adv = ["static void sc_advance(int phase, double t, const double* x, const double* p, double h, const double* f,",
           "                       double* xn, double* g, double* r, double* c, double* fn, double* w) {",
           "  const double* arg[5] = {&t, x, p, &h, f};",
           "  double* res[5] = {xn, g, r, c, fn};",
           "  switch (phase) {"]
    rhs = ["static void sc_rhs(int phase, double t, const double* x, const double* p, double* f, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double* res[1] = {f};",
           "  switch (phase) {"]
    knk = ["static void sc_kinks(int phase, double t, const double* x, const double* p, double* c, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double* res[1] = {c};",
           "  switch (phase) {"]
    wid = ["static void sc_widths(int phase, double t, const double* x, const double* p, double* c, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double* res[1] = {c};",
           "  switch (phase) {"]
    grd = ["static void sc_guards(int phase, double t, const double* x, const double* p,",
           "                      double* g, double* r, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double* res[2] = {g, r};",
           "  switch (phase) {"]
    jet = ["static void sc_jet(int phase, double t, const double* x, const double* p, double* f, double* fd,",
           "                   double* g, double* r, double* q, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double* res[5] = {f, fd, g, r, q};",
           "  switch (phase) {"]
    rst = ["static int sc_reset(int phase, int j, double t, const double* x, const double* p,",
           "                    double* xp, double* w) {",
           "  const double* arg[3] = {&t, x, p};",
           "  double code = 0.0;",
           "  double* res[2] = {xp, &code};",
           "  switch (phase * SA_MAX_GUARDS + j) {"]
    for phase, phase_set in functions.items():
        k = int(phase)
        adv.append(f"    case {k}: sc_adv_{k}(arg, res, 0, w, 0); break;")
        grd.append(f"    case {k}: sc_grd_{k}(arg, res, 0, w, 0); break;")
        jet.append(f"    case {k}: sc_jet_{k}(arg, res, 0, w, 0); break;")
        rhs.append(f"    case {k}: sc_rhs_{k}(arg, res, 0, w, 0); break;")
        if n_kinks[phase]:
            knk.append(f"    case {k}: sc_knk_{k}(arg, res, 0, w, 0); break;")
        if phase_set[5].nnz_out(0):
            wid.append(f"    case {k}: sc_wid_{k}(arg, res, 0, w, 0); break;")
        for j in range(len(phase_set) - RESETS_FROM):
            rst.append(f"    case {k * width + j}: sc_rst_{k}_{j}(arg, res, 0, w, 0); break;")
    adv += ["    default: break;", "  }", "}"]
    grd += ["    default: break;", "  }", "}"]
    jet += ["    default: break;", "  }", "}"]
    knk += ["    default: break;", "  }", "}"]
    wid += ["    default: break;", "  }", "}"]
    rhs += ["    default: break;", "  }", "}"]
    rst += ["    default: return -2;", "  }", "  return (int) lround(code);", "}"]
    return "\n".join(lines + adv + grd + jet + knk + wid + rhs + rst) + "\n"


#: Names of the generated files of a kernel: the translation unit and the automaton header it includes.
KERNEL_NAME = "soccer_kernel.c"
#: The hand-written C that the generated unit includes last, from the ``fmu/`` resource folder:
#: the event engine shared with the FMU, then the batch event loop. One translation unit, so
#: gcc inlines the engine's rules and its guard callbacks into the loop (a separately
#: compiled engine made kick-to-touchdown 24 % slower).
ENGINE_NAME = "soccer_events.c"
LOOP_NAME = "soccer_batch.c"


def generate_source(model: HybridModel, tableau: Tableau = RK6, lanes: bool = True) -> dict[str, str]:
    """The generated C files of the batch kernel of ``model``, by file name.

    Parameters
    ----------
    model : HybridModel
        The symbolic model; its structure (phases, guards, parameter layout)
        is compiled in, the parameter values are not.
    tableau : Tableau
        The Runge-Kutta method of every phase.
    lanes : bool
        Also generate the lane steps (:func:`lane_source`) of the phases that allow them.

    Returns
    -------
    dict of str to str
        :data:`KERNEL_NAME` (the automaton header, the model's steps and
        dispatch, then ``#include`` of :data:`ENGINE_NAME` and
        :data:`LOOP_NAME`) and the automaton header; identical models give identical text (it is the cache key).
    """
    functions = {ph: phase_functions(model, pm, tableau) for ph, pm in model.phases.items() if ph != Phase.REST}
    generator = ca.CodeGenerator(KERNEL_NAME, {"with_header": False, "casadi_real": "double"})
    launch = model.launch.function
    launch = ca.Function("sc_launch", launch.sx_in(), launch.call(launch.sx_in()))
    work = launch.sz_w()
    generator.add(launch)
    for phase_set in functions.values():
        for function in phase_set:
            generator.add(function)
            work = max(work, function.sz_w())
    header = f'#include "{HEADER_NAME}"\n#define SC_SZ_W {max(work, 1)}\n'
    header += _lanes(functions) if lanes else ""
    includes = "".join(f'#include "{name}"\n' for name in (ENGINE_NAME, LOOP_NAME))
    kernel = generator.dump() + "\n" + header + _dispatch(model, functions) + includes
    return {KERNEL_NAME: kernel, HEADER_NAME: automaton_header(model.automaton)}
