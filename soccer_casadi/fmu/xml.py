"""``modelDescription.xml`` (FMI 2.0 and 3.0) and ``buildDescription.xml`` (FMI 3.0).

Written from the :class:`~soccer_casadi.fmu.variables.FmuInterface`, the same
table the C configuration header comes from. ModelStructure follows each
standard: Outputs are every ``causality="output"`` variable; Derivatives (FMI 2)
/ ContinuousStateDerivative (FMI 3) every ``der(.)``; InitialUnknowns the
calculated outputs and the calculated states and derivatives (FMI 2.0.4
Sec. 2.2.8, FMI 3.0 Sec. 2.4.8). Dependencies are not listed, which the
standards define as "depends on all knowns": true for a hybrid model whose
outputs change with the phase.

Directional (and, in FMI 3, adjoint) derivatives are provided for the state
derivatives, forces and states with respect to the states and wind inputs.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from datetime import datetime, timezone

from soccer_casadi import __version__
from soccer_casadi.fmu.variables import FmuInterface, Variable
from soccer_casadi.model.params import ParameterError

#: SI base-unit exponents (and factor) of every unit the FMU declares.
UNITS: dict[str, dict[str, float]] = {
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "kg/m": {"kg": 1, "m": -1},
    "kg/m3": {"kg": 1, "m": -3},
    "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "deg": {"rad": 1, "factor": math.pi / 180},
}

LOG_CATEGORIES = {
    "logEvents": "every fired guard (touchdown, lift-off, rolling, rest) and the initialisation",
    "logStatusWarning": "calls that are ignored, such as a step after the simulation ended",
    "logStatusError": "rejected calls and values (always reported unless switched off)",
}

#: DefaultExperiment tolerance: what importers use unless told otherwise, for their ME solver and
#: (passed in fmi2SetupExperiment / fmi3EnterInitializationMode) for the FMU's co-simulation solver.
#: 1e-8 keeps event times within ~1e-5 s of simulate and is robust for CVode on stiff bounces.
DEFAULT_TOLERANCE = 1e-8
MODEL_NAME = "SoccerBall"
DESCRIPTION = "A kicked soccer ball in 3D (soccer-casadi hybrid model: kick, flight, contact (slip and stick), roll, rest)"


def _number(value: float) -> str:
    return repr(float(value))


def _units(interface: FmuInterface) -> ET.Element:
    used = sorted({v.unit for v in interface.variables if v.unit})
    unknown = [u for u in used if u not in UNITS]
    if unknown:
        raise ParameterError(
            f"cannot export unit(s) {', '.join(unknown)} to an FMU: add their SI definition to fmu_xml.UNITS"
        )
    element = ET.Element("UnitDefinitions")
    for name in used:
        unit = ET.SubElement(element, "Unit", name=name)
        exponents = {k: str(int(v)) if k != "factor" else _number(v) for k, v in UNITS[name].items()}
        ET.SubElement(unit, "BaseUnit", exponents)
    return element


def _log_categories() -> ET.Element:
    element = ET.Element("LogCategories")
    for name, description in LOG_CATEGORIES.items():
        ET.SubElement(element, "Category", name=name, description=description)
    return element


#: DefaultExperiment stepSize (s): the communication step importers use unless told otherwise
#: (PathSim requires one; container tools warn without it). 0.01 s samples the flight at 100 Hz,
#: finer than ball-tracking data (25-50 Hz), so a ball at 30 m/s moves 0.3 m between outputs; the
#: FMU locates and fires every bounce inside a step itself, so the step need not resolve contacts.
DEFAULT_STEP_SIZE = 0.01


def _experiment(stop_time: float) -> ET.Element:
    return ET.Element("DefaultExperiment", startTime="0.0", stopTime=_number(stop_time),
                      tolerance=_number(DEFAULT_TOLERANCE), stepSize=_number(DEFAULT_STEP_SIZE))


def _root(version: str, guid_attribute: str, guid: str, extra: dict[str, str]) -> ET.Element:
    attributes = {
        "fmiVersion": version,
        "modelName": MODEL_NAME,
        guid_attribute: guid,
        "description": DESCRIPTION,
        "generationTool": f"soccer-casadi {__version__}",
        "generationDateAndTime": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "structured",
    }
    attributes.update(extra)
    return ET.Element("fmiModelDescription", attributes)


def _text(root: ET.Element) -> str:
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _common_attributes(variable: Variable) -> dict[str, str]:
    attributes = {"name": variable.name, "valueReference": str(variable.vr), "description": variable.description,
                  "causality": variable.causality, "variability": variable.variability}
    if variable.initial is not None:
        attributes["initial"] = variable.initial
    return attributes


def _initial_unknowns(interface: FmuInterface) -> list[Variable]:
    return [
        v for v in interface.variables
        if (v.causality == "output" and v.initial == "calculated")
        or (v.kind in ("state", "derivative") and v.initial == "calculated")
    ]


def model_description_fmi2(interface: FmuInterface, guid: str, model_identifier: str,
                           source_files: list[str], stop_time: float) -> str:
    """The FMI 2.0 ``modelDescription.xml`` (model exchange and co-simulation)."""
    root = _root("2.0", "guid", guid, {"numberOfEventIndicators": str(interface.n_event_indicators)})
    shared = {"modelIdentifier": model_identifier, "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "canNotUseMemoryManagementFunctions": "false", "providesDirectionalDerivative": "true"}
    me = ET.SubElement(root, "ModelExchange", {**shared, "completedIntegratorStepNotNeeded": "true"})
    cs = ET.SubElement(root, "CoSimulation", {**shared, "canHandleVariableCommunicationStepSize": "true",
                                              "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0"})
    for interface_element in (me, cs):
        files = ET.SubElement(interface_element, "SourceFiles")
        for name in source_files:
            if name.endswith(".c"):
                ET.SubElement(files, "File", name=name)
    root.append(_units(interface))
    root.append(_log_categories())
    root.append(_experiment(stop_time))
    variables = ET.SubElement(root, "ModelVariables")
    listed = [v for v in interface.variables if v.kind not in ("time", "indicator")]
    index = {v.vr: i + 1 for i, v in enumerate(listed)}
    for v in listed:
        scalar = ET.SubElement(variables, "ScalarVariable", _common_attributes(v))
        typed = ET.SubElement(scalar, "Integer" if v.type == "integer" else "Real")
        if v.derivative_of is not None:
            typed.set("derivative", str(index[v.derivative_of]))
        if v.start is not None:
            typed.set("start", _number(v.start) if v.type == "real" else str(int(v.start)))
        if v.unit:
            typed.set("unit", v.unit)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, chosen in (
        ("Outputs", [v for v in listed if v.causality == "output"]),
        ("Derivatives", [v for v in listed if v.kind == "derivative"]),
        ("InitialUnknowns", _initial_unknowns(interface)),
    ):
        block = ET.SubElement(structure, tag)
        for v in chosen:
            ET.SubElement(block, "Unknown", index=str(index[v.vr]))
    return _text(root)


def model_description_fmi3(interface: FmuInterface, guid: str, model_identifier: str, stop_time: float) -> str:
    """The FMI 3.0 ``modelDescription.xml`` (model exchange and co-simulation)."""
    root = _root("3.0", "instantiationToken", guid, {})
    shared = {"modelIdentifier": model_identifier, "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
              "providesDirectionalDerivatives": "true", "providesAdjointDerivatives": "true"}
    ET.SubElement(root, "ModelExchange", {**shared, "needsCompletedIntegratorStep": "false"})
    ET.SubElement(root, "CoSimulation", {**shared, "canHandleVariableCommunicationStepSize": "true",
                                         "maxOutputDerivativeOrder": "0", "hasEventMode": "false",
                                         "canReturnEarlyAfterIntermediateUpdate": "false",
                                         "providesIntermediateUpdate": "false"})
    root.append(_units(interface))
    root.append(_log_categories())
    root.append(_experiment(stop_time))
    variables = ET.SubElement(root, "ModelVariables")
    for v in interface.variables:
        attributes = _common_attributes(v)
        if v.derivative_of is not None:
            attributes["derivative"] = str(v.derivative_of)
        if v.start is not None:
            attributes["start"] = _number(v.start) if v.type == "real" else str(int(v.start))
        if v.unit:
            attributes["unit"] = v.unit
        ET.SubElement(variables, "Int32" if v.type == "integer" else "Float64", attributes)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, chosen in (
        ("Output", [v for v in interface.variables if v.causality == "output"]),
        ("ContinuousStateDerivative", interface.of_kind("derivative")),
        ("InitialUnknown", _initial_unknowns(interface)),
        ("EventIndicator", interface.of_kind("indicator")),
    ):
        for v in chosen:
            ET.SubElement(structure, tag, valueReference=str(v.vr))
    return _text(root)


def build_description_fmi3(model_identifier: str, source_files: list[str]) -> str:
    """The FMI 3.0 ``sources/buildDescription.xml``: how to compile the shipped sources."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    file_set = ET.SubElement(configuration, "SourceFileSet", language="C99")
    for name in source_files:
        if name.endswith(".c"):
            ET.SubElement(file_set, "SourceFile", name=name)
    ET.SubElement(file_set, "PreprocessorDefinition", name="CASADI_SYMBOL_EXPORT", value="")
    ET.SubElement(configuration, "Library", name="m")
    return _text(root)
