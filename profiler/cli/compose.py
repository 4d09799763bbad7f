"""The composition: the one place that builds the concrete objects a flight is made of.

Every caller that flies gets its brain, its HAL (the simulator, the simulator paced in real
time, the float's serial board) and its log from here: the commands, the sweep's worker
(profiler/cli/sweep_worker.py), the tests and the benchmarks. It is also the one module of
`profiler` that imports the simulator, lazily, when a flight needs one (pyproject.toml's
import-linter contracts allow it and nothing else); so a replay runs exactly the brain a live
run runs, and a sweep's run exactly what `profiler simulate` flies.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from common.errors import InputError
from common import yamlfile
from profiler.cli.common import DEFAULT_PORT, LoadedCalibration, check_seed, default_log_path, package_version
from profiler.brain.config import FloatConfig, load_config
from profiler.brain.mission import Mission, load_mission

if TYPE_CHECKING:
    from profiler.brain import Brain
    from profiler.tools.calibration import CalibrationFile
    from profiler.log import LogContents, RunLog
    from profiler.tools.preflight import FlightPlan


def build_brain(mission: Mission, config: FloatConfig,
                calibration: "CalibrationFile | None" = None) -> "Brain":
    """The brain for a mission: the one place where simulate, run, replay and calibrate build
    it, so a replay runs exactly what a live run runs. With a calibration the brain starts at
    the calibrated neutral position: x_n(z) = neutral_piston_mm + drift (z - depth_m) becomes
    the configuration's surface-referenced neutral_offset_mm and neutral_drift_mm_per_m, which
    start the integrator, the feedforward and the depth filter's neutral state."""
    from profiler.brain import Brain

    if calibration is None:
        return Brain(mission, config)
    from profiler.tools.calibration import apply_calibration

    config = apply_calibration(config, calibration)
    return Brain(mission, config, neutral_mm=config.neutral_offset_mm)


# -- the calibration a run starts from ------------------------------------------------------

def load_calibration(given: str | None, config: FloatConfig, config_text: str,
                     config_file: str | None) -> LoadedCalibration | None:
    """`given` (--calibration), else the float configuration's `calibration:` (relative to
    that file), else none: a calibration is never picked up silently. Bad files are
    InputErrors."""
    from profiler.tools.calibration import load_calibration as load

    if given:
        cal, text = load(given)
        return LoadedCalibration(cal, text, str(given), "--calibration")
    if config.calibration is None:
        return None
    path = Path(config_file).parent / config.calibration  # type: ignore[arg-type]
    if not path.is_file():
        doc = yamlfile.parse(config_text, str(config_file))
        what = "is not a file" if path.exists() else "no such file"
        raise InputError(doc.problem(("calibration",), f"calibration: {path}: {what} (the path is "
                                                        f"relative to the float configuration)"))
    cal, text = load(path)
    return LoadedCalibration(cal, text, str(path), "the float configuration")


def embedded_calibration(contents: "LogContents") -> LoadedCalibration | None:
    """The calibration a logged run started from (attachment calibration.yaml): a replay
    starts from it too, whatever the embedded float.yaml's calibration: names."""
    from profiler.tools.calibration import parse_calibration

    text = contents.attachments.get("calibration.yaml")
    if text is None:
        return None
    name = f"{contents.path}:calibration.yaml"
    return LoadedCalibration(parse_calibration(yamlfile.parse(text, name)), text, name, "embedded in the log")


class Inputs(NamedTuple):
    """A command's validated files: the float configuration, the calibration, the mission."""

    config: FloatConfig
    config_text: str
    calibration: LoadedCalibration | None
    mission: Mission


def load_inputs(args: argparse.Namespace) -> Inputs:
    """--config, then --calibration (else the configuration's), then the mission, each
    checked (InputError, nothing started)."""
    config, config_text = load_config(args.config)
    calibration = load_calibration(getattr(args, "calibration", None), config, config_text, args.config)
    mission = load_mission(args.mission, config)
    return Inputs(config, config_text, calibration, mission)


# -- the HALs -------------------------------------------------------------------------------

def load_plant(path: str | None) -> tuple[Any, str]:
    """The simulated float (sim.plant.PlantConfig) of a plant file, or the default one, and
    the file's text ("" for the default)."""
    from sim.plant_file import load_plant as read_plant  # only the composition imports the simulator

    return read_plant(path)


def plant_from_data(data: Any) -> Any:
    """A plant from plain data (a sweep's drawn plant); pydantic's ValidationError if bad."""
    from sim.plant import PlantConfig  # only the composition imports the simulator

    return PlantConfig.model_validate(data)


def sim_hal(plant: Any, seed: int) -> Any:
    """The simulator, as fast as the CPU allows."""
    from sim.simhal import SimHal  # only the composition imports the simulator

    return SimHal(plant, seed=seed)


def paced_sim_hal(plant: Any, seed: int) -> Any:
    """The simulator paced in real time, as on the float (`run --hal sim`)."""
    from hal.paced import PacedHal

    return PacedHal(sim_hal(plant, seed))


def replay_hal(contents: "LogContents") -> Any:
    """The samples a log recorded, handed out as a HAL would (`profiler replay`)."""
    from profiler.tools.replay import LogHal

    return LogHal(contents)


def serial_hal(port: str | None, config: FloatConfig) -> Any:
    """The float's I/O board on `port` (default /dev/ttyACM0), as the configuration sets it up."""
    from hal.serial_hal import SerialHal

    return SerialHal(port or DEFAULT_PORT, config.serial,
                     water_density_kg_m3=config.water_density_kg_m3,
                     sample_period_s=config.sensors.dt_s, travel_mm=config.actuator.travel_mm,
                     max_voltage_v=config.actuator.max_voltage_v)


# -- the logs -------------------------------------------------------------------------------

def run_log(path: str | Path, *, simulated: bool) -> "RunLog":
    """A log written by this process (on the float, in a replay, a calibration, a sweep run)."""
    from profiler.log import RunLog

    return RunLog(path, simulated=simulated)


def simulation_log(path: str | Path) -> Any:
    """`profiler simulate`'s log: written by a second process, the same bytes, so that the
    tick loop does not wait for it."""
    from profiler.log import open_log

    return open_log(path, simulated=True, background=True)


@dataclass
class Setup:
    """What simulate, run and calibrate start from: validated inputs, the log's path, the brain."""

    config: FloatConfig
    config_text: str
    mission: Mission
    plant: object | None        # sim.plant.PlantConfig when the simulator flies, else None
    plant_text: str
    log_path: Path
    brain: "Brain"
    calibration: LoadedCalibration | None = None
    flight: "FlightPlan | None" = None  # what the pre-flight checks found


def setup(args: argparse.Namespace, *, simulated_plant: bool) -> Setup:
    """Load and check every input (InputError, nothing started) and prepare the log folder."""
    from profiler.cli.checks import plan
    from profiler.log import check_log_path

    config, config_text, calibration, mission = load_inputs(args)
    plant, plant_text = load_plant(args.plant) if simulated_plant else (None, "")
    check_seed(args)
    flight = plan(args, config, config_text, calibration, mission, plant)
    log_path = Path(args.log) if args.log else default_log_path(mission)
    check_log_path(log_path)  # before anything moves
    brain = build_brain(mission, config, calibration.file if calibration else None)
    return Setup(config, config_text, mission, plant, plant_text, log_path, brain, calibration, flight)


def start_log(log, setup: Setup, run: dict[str, str]) -> None:
    """The run's metadata and the files that let the log be replayed alone."""
    log.metadata("run", {**run, "profiler": package_version(), "mission": setup.mission.name,
                         "controller": setup.brain.controller})
    log.attach("mission.yaml", setup.mission.text)
    log.attach("float.yaml", setup.config_text or "# the default float configuration (the paper's float)\n")
    if setup.plant is not None:
        log.attach("plant.yaml", setup.plant_text or "# the default plant (the paper's identified float)\n")
    if setup.calibration is not None:
        log_calibration(log, setup.calibration)


def log_calibration(log, loaded: LoadedCalibration) -> None:
    """Embed the calibration a run starts from: attachment calibration.yaml, metadata calibration."""
    c = loaded.file
    log.attach("calibration.yaml", loaded.text)
    log.metadata("calibration", {"file": loaded.source, "from": loaded.how, "depth_m": repr(c.depth_m),
                                 "neutral_piston_mm": repr(c.neutral_piston_mm),
                                 "neutral_drift_mm_per_m": repr(c.neutral_drift_mm_per_m),
                                 "uncertainty_mm": repr(c.uncertainty_mm),
                                 "surface_neutral_mm": repr(c.surface_neutral_mm)})
