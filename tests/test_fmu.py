"""The FMU export (issue 5): standards-clean FMI 2 and 3 FMUs that agree with ``simulate``.

FMUs are built once per session. References are ``Simulator`` runs of the
same scenario sampled on the same grid, so positions are compared at exactly
the same times; event times come from the FMU's ``last_event_time`` output.
"""

from __future__ import annotations

import ctypes
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

from soccer_casadi.model import config
from soccer_casadi.cli.main import main
from soccer_casadi.fmu.check import (
    CHECK_WIND, EVENT_TIME_TOLERANCE, OUTPUTS, POSITION_TOLERANCE, FmuChecker, compare, run_fmu,
)
from soccer_casadi.fmu.export import (
    PLATFORM_FOLDER, build_fmu, compile_sources, scenario_from_json, scenario_json, scenario_of_fmu,
)
from soccer_casadi.fmu.model_code import FUNCTION_NAMES, model_functions, start_function
from soccer_casadi.fmu.variables import KICK_FORCE_PARAMETERS, WIND_PARAMETERS, fmu_interface
from soccer_casadi.model.hybrid import HybridModel
from soccer_casadi.model.params import Air, Ground, Kick, Scenario, Settings
from soccer_casadi.simulation.simulator import Simulator

#: The paper's case study (Section 4): v0 = 20 m/s, theta0 = beta0 = 30 deg, per-axis drag, no ground.
PAPER = Scenario(air=Air(drag="paper"), ground=Ground(), settings=Settings(t_end=3.0))
#: A multi-bounce kick on the rigid plate: three bounces within 5 s.
BOUNCES = Scenario(ground=config.load_ground("rigid"), settings=Settings(t_end=5.0))
SCENARIOS = {"paper": PAPER, "bounces": BOUNCES}
STEPS = (1e-3, 0.1)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory) -> dict[tuple[str, int], Path]:
    """The FMUs of both scenarios for FMI 2 and FMI 3."""
    folder = tmp_path_factory.mktemp("fmus")
    return {
        (name, version): build_fmu(scenario, version, folder / f"{name}{version}.fmu")
        for name, scenario in SCENARIOS.items()
        for version in (2, 3)
    }


_references: dict = {}


def reference(name: str, step: float, **overrides: float):
    """``simulate`` of one scenario sampled every ``step`` (s), cached."""
    key = (name, step, tuple(sorted(overrides.items())))
    if key not in _references:
        model = HybridModel(SCENARIOS[name])
        p = model.layout.values(**overrides)
        _references[key] = Simulator(model).run(p=p, t_end=SCENARIOS[name].settings.t_end, dt=step)
    return _references[key]


@pytest.mark.parametrize("name", config.available("scenario"))
def test_the_scenario_stored_in_an_fmu_reads_back_equal(name):
    """Every shipped scenario file, and the variants below, survive the FMU's scenario.json."""
    for scenario in [config.load_scenario(name), *VARIANTS.values()]:
        assert scenario_from_json(scenario_json(scenario), name) == scenario


def test_reference_kicks_are_what_they_claim():
    """The paper case ends at its one touchdown; the bounce case bounces at least three times."""
    assert [e.kind for e in reference("paper", 0.1).events] == ["apex", "touchdown"]
    assert len(reference("bounces", 0.1).events_of("touchdown")) >= 3
    assert len(reference("bounces", 0.1).events_of("liftoff")) >= 3


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_fmpy_validator_finds_no_problems(fmus, name, version):
    assert validate_fmu(str(fmus[name, version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_holds_binary_sources_and_description(fmus, version):
    with zipfile.ZipFile(fmus["bounces", version]) as archive:
        names = set(archive.namelist())
    assert f"binaries/{PLATFORM_FOLDER[version]}/SoccerBall.so" in names
    assert {"sources/model_functions.c", "sources/soccer_instance.c", f"sources/soccer_fmi{version}.c",
            "sources/model_config.h", "resources/scenario.json", "resources/build.json",
            "modelDescription.xml"} <= names
    assert ("sources/buildDescription.xml" in names) == (version == 3)


@pytest.mark.parametrize("version", [2, 3])
def test_variables_carry_units_and_map_every_model_parameter(fmus, version):
    description = fmpy.read_model_description(str(fmus["bounces", version]))
    variables = {v.name: v for v in description.modelVariables}
    units = {u.name: u for u in description.unitDefinitions}
    assert variables["v0"].unit == "m/s" and variables["theta0"].unit == "deg"
    assert units["deg"].baseUnit.rad == 1 and units["deg"].baseUnit.factor == pytest.approx(np.pi / 180)
    assert units["N"].baseUnit.kg == 1 and units["N"].baseUnit.m == 1 and units["N"].baseUnit.s == -2
    assert all(variables[f"wind_{a}"].causality == "input" for a in "xyz")
    assert {"drag_force_x", "contact_force_y", "phase", "x", "vz"} <= {
        v.name for v in description.modelVariables if v.causality == "output"
    }
    model = HybridModel(BOUNCES)
    mapped = set(model.layout.names) - set(WIND_PARAMETERS) - set(KICK_FORCE_PARAMETERS) - {"kick_duration"}
    assert mapped <= {v.name for v in description.modelVariables if v.causality == "parameter"}
    assert all(float(variables[n].start) == pytest.approx(model.layout.values()[model.layout.index(n)]) for n in mapped)
    assert all(v.description for v in description.modelVariables if v.name != "time")
    assert [variables[n].initial for n in ("x", "y", "z", "vx", "wz")] == ["exact"] * 3 + ["calculated"] * 2


@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_runs_agree_with_simulate(fmus, name, version, fmi_type, step):
    """Touchdown (and every other event) within 1e-4 s, positions within 1e-3 m, nothing missed."""
    result = run_fmu(fmus[name, version], fmi_type, step, SCENARIOS[name].settings.t_end)
    agreement = compare(result, reference(name, step))
    assert agreement.event_time_error <= EVENT_TIME_TOLERANCE, agreement.describe()
    assert agreement.position_error <= POSITION_TOLERANCE, agreement.describe()
    low, high = agreement.events_expected
    assert low <= agreement.events_seen <= high, agreement.describe()
    assert agreement.events_seen >= (2 if name == "bounces" else 1)


#: Structures beyond the two main cases: a half-sine kick phase off the centre, spin with Magnus
#: lift and Cd(Re)/C_L(S) tables, and a log-profile wind (its reference-height wind as the inputs).
VARIANTS = {
    "kick_phase": Scenario(ground=config.load_ground("grass"), settings=Settings(t_end=4.0),
                           kick=Kick(duration=0.01, profile="half_sine", lever_arm=(0.0, -0.03, 0.05))),
    "spin_tables": Scenario(ground=config.load_ground("turf"), settings=Settings(t_end=4.0),
                            air=Air(drag="table", lift="table"), kick=Kick(spin=(12.0, 18.0, -6.0))),
    "log_wind": Scenario(ground=config.load_ground("grass"), settings=Settings(t_end=4.0),
                         air=Air(wind=(-5.0, 0.0, 2.0), wind_profile="log")),
}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_structural_variants_agree_with_simulate(name, tmp_path):
    scenario = VARIANTS[name]
    path = build_fmu(scenario, 2, tmp_path / f"{name}.fmu")
    assert validate_fmu(str(path)) == []
    model = HybridModel(scenario)
    ref = Simulator(model).run(t_end=scenario.settings.t_end, dt=0.1)
    assert len(ref.events) >= 3
    for fmi_type in ("CoSimulation", "ModelExchange"):
        agreement = compare(run_fmu(path, fmi_type, 0.1, scenario.settings.t_end), ref)
        assert agreement.passed, f"{fmi_type}: {agreement.describe()}"


@settings(max_examples=12, deadline=None)
@given(
    v0=st.floats(6.0, 32.0), theta=st.floats(5.0, 65.0), beta=st.floats(-40.0, 40.0),
    spin_y=st.floats(-60.0, 60.0), step=st.sampled_from([0.01, 0.07, 0.25]),
    fmi_type=st.sampled_from(["CoSimulation", "ModelExchange"]),
)
def test_random_kicks_fire_the_same_events_as_simulate(fmus, v0, theta, beta, spin_y, step, fmi_type):
    """Any kick on the rigid plate, any communication step, either interface: the same events at the same times.

    (Searched with 80 co-simulation and 40 model-exchange examples and spin up to 120 rad/s while
    developing; 12 here keep the suite fast.)
    """
    path = fmus["bounces", 2]
    starts = {"v0": v0, "theta0": theta, "beta0": beta, "spin0_y": spin_y}
    tolerance = 1e-10 if fmi_type == "CoSimulation" else 1e-8
    result = fmpy.simulate_fmu(str(path), fmi_type=fmi_type, stop_time=BOUNCES.settings.t_end,
                               output_interval=step, relative_tolerance=tolerance, start_values=starts,
                               output=OUTPUTS)
    scenario = BOUNCES.replace(kick=Kick(v0=v0, theta_deg=theta, beta_deg=beta, spin=(0.0, spin_y, 0.0)))
    ref = Simulator(HybridModel(scenario)).run(t_end=scenario.settings.t_end, dt=step)
    agreement = compare(result, ref)
    assert agreement.passed, agreement.describe()
    assert agreement.events_seen >= 2


def test_co_simulation_honours_the_importers_tolerance(fmus):
    """A looser tolerance is used (the results move) and stays accurate; the default experiment asks 1e-8."""
    description = fmpy.read_model_description(str(fmus["bounces", 3]))
    assert float(description.defaultExperiment.tolerance) == 1e-8
    ref = reference("bounces", 0.1)
    errors = {}
    for tolerance in (1e-5, 1e-10):
        result = fmpy.simulate_fmu(str(fmus["bounces", 3]), fmi_type="CoSimulation", output_interval=0.1,
                                   stop_time=BOUNCES.settings.t_end, relative_tolerance=tolerance, output=OUTPUTS)
        agreement = compare(result, ref)
        assert agreement.passed, agreement.describe()
        errors[tolerance] = agreement.position_error
    assert errors[1e-5] > 10 * errors[1e-10]


def test_co_simulation_locates_a_bounce_inside_a_long_step(fmus):
    """A whole bounce (touchdown and lift-off, 8 ms apart) inside one 100 ms step: every event of it is fired."""
    result = run_fmu(fmus["bounces", 2], "CoSimulation", 0.1, 3.0)
    ref = reference("bounces", 0.1)
    touchdown, liftoff = ref.events_of("touchdown")[0], ref.events_of("liftoff")[0]
    row = int(np.searchsorted(result["time"], touchdown.t))
    assert result["time"][row - 1] < touchdown.t < liftoff.t < result["time"][row]  # one step holds both
    bounce = [e for e in ref.events if touchdown.t <= e.t <= liftoff.t]  # touchdown, the grip (stick, slip), lift-off
    assert len(bounce) >= 2
    assert result["event_count"][row] - result["event_count"][row - 1] == len(bounce)
    assert abs(result["last_event_time"][row] - liftoff.t) < 1e-8
    assert result["phase"][row] == 1  # flying again at the step end


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("version", [2, 3])
def test_wind_input_matches_simulate_with_the_same_wind(fmus, version, fmi_type):
    result = run_fmu(fmus["bounces", version], fmi_type, 0.1, BOUNCES.settings.t_end, CHECK_WIND)
    windy = reference("bounces", 0.1, **CHECK_WIND)
    still = reference("bounces", 0.1)
    assert np.max(np.abs(windy.position[-1] - still.position[-1])) > 1.0  # the wind matters
    agreement = compare(result, windy)
    assert agreement.passed, agreement.describe()


def test_parameters_set_by_name_change_the_kick_as_in_simulate(fmus):
    """v0, theta0, mass and cd given as start values equal a scenario with those numbers."""
    changed = {"v0": 24.0, "theta0": 35.0, "beta0": -10.0, "mass": 0.45, "cd": 0.3}
    result = fmpy.simulate_fmu(str(fmus["paper", 2]), fmi_type="CoSimulation", stop_time=3.0, output_interval=0.01,
                               start_values=changed, output=["x", "z", "event_count", "last_event_time"])
    scenario = PAPER.replace(kick=Kick(v0=24.0, theta_deg=35.0, beta_deg=-10.0),
                             air=Air(drag="paper", cd=0.3), ball=PAPER.ball.__class__(mass=0.45))
    landing = Simulator(HybridModel(scenario)).run(t_end=3.0).landing
    assert result["last_event_time"][-1] == pytest.approx(landing.t, abs=1e-8)
    assert result["x"][-1] == pytest.approx(landing.position[0], abs=1e-6)
    assert result["z"][-1] == pytest.approx(landing.position[2], abs=1e-6)


def test_generated_functions_are_the_ones_the_wrapper_calls():
    """model_functions yields FUNCTION_NAMES in order, and fmu/soccer_model.c calls each of them."""
    model = HybridModel(BOUNCES)
    assert tuple(f.name() for f in model_functions(model, fmu_interface(model))) == FUNCTION_NAMES
    wrapper = (Path(__file__).resolve().parent.parent / "fmu" / "soccer_model.c").read_text()
    assert all(f"{name}," in wrapper or f"({name}," in wrapper for name in FUNCTION_NAMES)


def test_start_function_equals_the_models_initial_state_and_phase():
    """sc_start reproduces HybridModel.initial_state/initial_phase, spin from a lever arm included."""
    scenarios = [
        Scenario(kick=Kick(v0=22.0, theta_deg=20.0, beta_deg=10.0, lever_arm=(0.0, -0.05, 0.06), spin=(1, 2, 3))),
        Scenario(ground=config.load_ground("grass"), kick=Kick(v0=5.0, theta_deg=0.0, beta_deg=0.0)),
        Scenario(ground=config.load_ground("grass"), kick=Kick(v0=5.0, theta_deg=-30.0, beta_deg=0.0)),
        Scenario(ground=config.load_ground("grass"), kick=Kick(v0=3.0, theta_deg=0.0, beta_deg=0.0,
                                                               spin=(0.0, 0.0, -3.0 / 0.1143))),
    ]
    for scenario in scenarios:
        model = HybridModel(scenario)
        kick = scenario.kick
        x0, _, phase = start_function(model)([kick.v0, kick.theta_deg, kick.beta_deg, *kick.spin],
                                             kick.position, model.layout.values())
        expected = model.initial_state()
        np.testing.assert_allclose(np.asarray(x0).ravel(), expected, rtol=1e-14, atol=1e-12)
        assert int(phase) == model.initial_phase(expected)
    assert len({int(start_function(HybridModel(s))(
        [s.kick.v0, s.kick.theta_deg, s.kick.beta_deg, *s.kick.spin], s.kick.position,
        HybridModel(s).layout.values())[2]) for s in scenarios[1:]}) >= 2  # the cases reach different phases


def _slave(path: Path, version: int, folder: Path, name: str):
    description = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(folder / f"{name}_{version}"))
    cls = FMU2Slave if version == 2 else FMU3Slave
    token = description.guid if version == 2 else description.instantiationToken
    slave = cls(guid=token, unzipDirectory=unzipped,
                modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate()
    vrs = {v.name: v.valueReference for v in description.modelVariables}
    return slave, vrs


def _start(slave, version: int, vrs: dict, **values: float) -> None:
    if version == 2:
        slave.setupExperiment(startTime=0.0)
    setter = slave.setReal if version == 2 else slave.setFloat64
    if values:
        setter([vrs[k] for k in values], list(values.values()))
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def _read(slave, version: int, vrs: dict) -> list[float]:
    getter = slave.getReal if version == 2 else slave.getFloat64
    return list(getter([vrs[n] for n in ("x", "y", "z", "vx", "vy", "vz", "wx", "last_event_time")]))


def _advance(slave, t: float, t_end: float, h: float) -> tuple[float, list]:
    samples = []
    while t < t_end - 1e-12:
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        samples.append(t)
    return t, samples


@pytest.mark.parametrize("version", [2, 3])
def test_state_save_continue_restore_continue_is_identical(fmus, version, tmp_path):
    slave, vrs = _slave(fmus["bounces", version], version, tmp_path, "rollback")
    _start(slave, version, vrs)
    h = 0.05
    t, _ = _advance(slave, 0.0, 1.0, h)
    state = slave.getFMUstate() if version == 2 else slave.getFMUState()
    serialized = slave.serializeFMUstate(state) if version == 2 else slave.serializeFMUState(state)
    runs = []
    for _ in range(3):
        values = []
        t_run = t
        while t_run < 3.0 - 1e-12:  # through the first bounce (t = 1.88 s)
            slave.doStep(currentCommunicationPoint=t_run, communicationStepSize=h)
            t_run += h
            values.append(_read(slave, version, vrs))
        runs.append(values)
        if len(runs) == 1:
            (slave.setFMUstate if version == 2 else slave.setFMUState)(state)
        else:
            restored = (slave.deSerializeFMUstate if version == 2 else slave.deserializeFMUState)(serialized)
            (slave.setFMUstate if version == 2 else slave.setFMUState)(restored)
    assert runs[0] == runs[1] == runs[2]
    assert runs[0][-1][7] > 1.8  # an event (the bounce) happened after the save point
    slave.terminate()
    slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_reset_then_a_new_run_repeats_the_first(fmus, version, tmp_path):
    slave, vrs = _slave(fmus["bounces", version], version, tmp_path, "reset")
    runs = []
    for starts in ({"v0": 21.0}, {}, {"v0": 21.0}):
        _start(slave, version, vrs, **starts)
        values = []
        t = 0.0
        while t < 2.5 - 1e-12:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
            t += 0.1
            values.append(_read(slave, version, vrs))
        runs.append(values)
        slave.reset()
    assert runs[0] == runs[2] and runs[0] != runs[1]  # reset restores the start values: v0 back to 20
    ref = reference("bounces", 0.1)
    assert runs[1][-1][0] == pytest.approx(ref.position[np.argmin(np.abs(ref.t - 2.5)), 0], abs=1e-6)
    slave.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_instances_with_different_parameters_do_not_interfere(fmus, version, tmp_path):
    """Two instances of one FMU and an FMU of another scenario, stepped in turn, equal solo runs.

    Up to 1.9 s: past the first bounce of the bounce case (1.88 s), before the paper case's touchdown.
    """
    def solo(path, name, **values):
        slave, vrs = _slave(path, version, tmp_path, name)
        _start(slave, version, vrs, **values)
        out = []
        t = 0.0
        while t < 1.9 - 1e-12:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
            t += 0.1
            out.append(_read(slave, version, vrs))
        slave.terminate()
        slave.freeInstance()
        return out

    alone_a = solo(fmus["bounces", version], "a_alone", v0=18.0)
    alone_b = solo(fmus["bounces", version], "b_alone", v0=25.0, mass=0.41)
    alone_c = solo(fmus["paper", version], "c_alone")
    slaves = [
        _slave(fmus["bounces", version], version, tmp_path, "a"),
        _slave(fmus["bounces", version], version, tmp_path, "b"),
        _slave(fmus["paper", version], version, tmp_path, "c"),
    ]
    _start(slaves[0][0], version, slaves[0][1], v0=18.0)
    _start(slaves[1][0], version, slaves[1][1], v0=25.0, mass=0.41)
    _start(slaves[2][0], version, slaves[2][1])
    together = [[], [], []]
    t = 0.0
    while t < 1.9 - 1e-12:
        for k, (slave, vrs) in enumerate(slaves):
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.1)
            together[k].append(_read(slave, version, vrs))
        t += 0.1
    assert together[0] == alone_a and together[1] == alone_b and together[2] == alone_c
    assert alone_a != alone_b
    for slave, _ in slaves:
        slave.terminate()
        slave.freeInstance()


def _listed_sources(unzipped: Path, version: int) -> list[str]:
    """The C files an importer compiles: modelDescription SourceFiles (FMI 2) or buildDescription (FMI 3)."""
    if version == 2:
        root = ET.parse(unzipped / "modelDescription.xml").getroot()
        return [f.get("name") for f in root.find("CoSimulation").find("SourceFiles")]
    root = ET.parse(unzipped / "sources" / "buildDescription.xml").getroot()
    return [f.get("name") for f in root.iter("SourceFile")]


@pytest.mark.parametrize("version", [2, 3])
def test_shipped_sources_rebuild_into_a_working_binary(fmus, version, tmp_path):
    path = fmus["bounces", version]
    unzipped = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "fmu")))
    clean = tmp_path / "clean"
    clean.mkdir()
    for name in _listed_sources(unzipped, version):
        shutil.copy(unzipped / "sources" / name, clean / name)
    for header in (unzipped / "sources").glob("*.h"):
        shutil.copy(header, clean / header.name)
    binary = unzipped / "binaries" / PLATFORM_FOLDER[version] / "SoccerBall.so"
    original = run_fmu(unzipped, "CoSimulation", 0.1, 3.0)
    binary.unlink()
    compile_sources(clean, binary)
    rebuilt = run_fmu(unzipped, "CoSimulation", 0.1, 3.0)
    for field in ("x", "y", "z", "event_count", "last_event_time"):
        np.testing.assert_allclose(rebuilt[field], original[field], rtol=0, atol=1e-12)


def _model_exchange(path: Path, version: int, folder: Path, starts: dict):
    """An FMU instance in continuous-time mode after initialisation from ``starts``."""
    description = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(folder))
    cls = FMU2Model if version == 2 else FMU3Model
    token = description.guid if version == 2 else description.instantiationToken
    fmu = cls(guid=token, unzipDirectory=unzipped, modelIdentifier=description.modelExchange.modelIdentifier,
              instanceName="jacobian")
    fmu.instantiate()
    vrs = {v.name: v.valueReference for v in description.modelVariables}
    if version == 2:
        fmu.setupExperiment(startTime=0.0)
    (fmu.setReal if version == 2 else fmu.setFloat64)([vrs[k] for k in starts], list(starts.values()))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates() if version == 2 else fmu.updateDiscreteStates()
    fmu.enterContinuousTimeMode()
    return fmu, vrs, description


#: Start values that put the ball in flight, in ground contact (below its resting height, falling) and
#: rolling (on the ground, level, spin matching its speed: no slip; r = 0.1143 m).
JACOBIAN_STARTS = {
    1: {"spin0_x": 5.0, "spin0_y": 20.0, "spin0_z": -7.0},
    2: {"y": -0.002, "theta0": -30.0},
    3: {"theta0": 0.0, "beta0": 0.0, "v0": 5.0, "spin0_z": -5.0 / 0.1143},
}


@pytest.mark.parametrize("phase", sorted(JACOBIAN_STARTS))
@pytest.mark.parametrize("version", [2, 3])
def test_directional_derivatives_match_finite_differences(fmus, version, phase, tmp_path):
    """d(derivatives, forces)/d(states, wind) from the FMU equals central differences of its own outputs."""
    fmu, vrs, description = _model_exchange(fmus["bounces", version], version, tmp_path, JACOBIAN_STARTS[phase])
    get = fmu.getReal if version == 2 else fmu.getFloat64
    assert (fmu.getInteger if version == 2 else fmu.getInt32)([vrs["phase"]])[0] == phase
    states = ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"]
    forces = [v.name for v in description.modelVariables if "_force_" in v.name]
    unknowns = [vrs[f"der({s})"] for s in states] + [vrs[f] for f in forces]
    knowns = [vrs[s] for s in states] + [vrs[f"wind_{a}"] for a in "xyz"]
    x0 = np.array(get([vrs[s] for s in states]))
    w0 = np.array([1.5, 0.0, -0.8])

    def evaluate(point):
        fmu.setContinuousStates((ctypes.c_double * 9)(*point[:9]), 9)
        (fmu.setReal if version == 2 else fmu.setFloat64)(knowns[9:], list(point[9:]))
        return np.array(get(unknowns))

    point = np.r_[x0, w0]
    differences = np.zeros((len(unknowns), 12))
    for k in range(12):
        h = 1e-6 * max(1.0, abs(point[k]))
        step = np.eye(12)[k] * h
        differences[:, k] = (evaluate(point + step) - evaluate(point - step)) / (2 * h)
    evaluate(point)
    forward = np.column_stack([
        fmu.getDirectionalDerivative(unknowns, knowns, list(np.eye(12)[k])) for k in range(12)
    ])
    scale = np.max(np.abs(forward))
    assert np.max(np.abs(forward[:, 9:])) > 1e-3  # the wind inputs act on the ball through the drag
    np.testing.assert_allclose(forward, differences, rtol=1e-6, atol=1e-9 * scale)
    if version == 3:  # the adjoint is the transpose: row i of J from seed e_i
        adjoint = np.vstack([
            fmu.getAdjointDerivative(unknowns, knowns, list(np.eye(len(unknowns))[i]), nSensitivity=12)
            for i in range(len(unknowns))
        ])
        np.testing.assert_allclose(adjoint, forward, rtol=1e-14, atol=1e-14 * scale)
    fmu.terminate()
    fmu.freeInstance()


#: Warnings the wrapper must compile without; CasADi's generated code leaves parameters unused.
STRICT_FLAGS = ("-Wall", "-Wextra", "-Wno-unused-parameter", "-pedantic", "-Werror")


@pytest.mark.parametrize("version", [2, 3])
def test_sources_compile_cleanly_and_export_only_fmi_functions(fmus, version, tmp_path):
    """No warnings; internal symbols hidden, so FMUs of different scenarios load side by side."""
    unzipped = Path(fmpy.extract(str(fmus["paper", version]), unzipdir=str(tmp_path / "fmu")))
    library = compile_sources(unzipped / "sources", tmp_path / "strict.so", extra_flags=STRICT_FLAGS)
    loaded = ctypes.CDLL(str(library))
    assert getattr(loaded, f"fmi{version}GetVersion")
    for internal in ("sc_rhs", "sm_rhs", "sc_do_step", "solver_advance", "sc_fire"):
        with pytest.raises(AttributeError):
            getattr(loaded, internal)


def test_cli_builds_an_fmu_and_its_check_passes(tmp_path, capsys):
    target = tmp_path / "SoccerBall2.fmu"
    assert main(["fmu", "build", "--fmi", "2", "-o", str(target), "--drag", "paper", "--ground", "none",
                 "--t-end", "2.5"]) == 0
    assert scenario_of_fmu(target).air.drag == "paper"
    figure = tmp_path / "check.png"
    assert main(["fmu", "check", str(target), "--plot", str(figure)]) == 0
    out = capsys.readouterr().out
    assert figure.stat().st_size > 20_000
    assert "8 of 8 checks passed" in out and "FAIL" not in out


def test_check_notices_an_fmu_built_from_other_model_code(fmus, tmp_path):
    """An FMU whose stored model-code digest differs from what the code generates now fails the first check."""
    stale = tmp_path / "stale.fmu"
    with zipfile.ZipFile(fmus["paper", 2]) as source, zipfile.ZipFile(stale, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "resources/build.json":
                data = data.replace(b'"model_code_sha256": "', b'"model_code_sha256": "0')
            target.writestr(item, data)
    first, *others = FmuChecker(stale).run()
    assert first.name == "model code unchanged since the build" and not first.passed
    assert "rebuild it" in first.detail
    assert all(c.passed for c in others)  # the FMU itself is fine


@pytest.mark.parametrize("argv, message", [
    (["fmu", "build", "--fmi", "2", "-o", "ball.zip"], "must end in .fmu"),
    (["fmu", "check", "no_such.fmu"], "no such file"),
    (["fmu", "check", __file__], "not an FMU"),
    (["fmu", "build", "--fmi", "3", "-o", "x.fmu", "--mass", "-1"], "mass"),
])
def test_cli_errors_are_one_line_and_status_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
