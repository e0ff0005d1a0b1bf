"""Type stubs for armsim: the same core as the armsim command, from Python."""
import os
from typing import Any, Iterable, Literal, Optional, TypedDict, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

__all__ = ["InputError", "IncompleteError", "Scene", "Setup", "NominalModel", "Controller", "Result", "Env",
           "load_scene", "run", "compare", "comparison_table", "league", "sweep", "slurm_jobs", "merge", "bench",
           "render", "render_runs", "train", "controllers", "scenes", "load_plugin", "allow_scene_plugins",
           "version"]

_Array = npt.NDArray[np.float64]
_StrPath = Union[os.PathLike[str], str]
# A scene argument: a loaded Scene, or a shipped scene's name or a scene file (as load_scene takes).
_SceneLike = Union["Scene", os.PathLike[str], str]
# A controller argument: a registered name ("ctc", a plug-in's) or a Controller instance.
_ControllerLike = Union[str, "Controller"]


class _MotorParams(TypedDict):
    Ra: float
    KE: float
    KT: float
    Bm: float
    Jm: float
    gear: float


class _ControllerEntry(TypedDict):
    name: str
    summary: str
    plugin: str


class _RenderResult(TypedDict):
    path: str
    frames: int
    gl: str


class InputError(ValueError):
    """Bad input (scene, key, value, option), with the armsim command's message."""


class IncompleteError(RuntimeError):
    """Runs that did not complete: outputs kept, marked INCOMPLETE; `result` is what the call returns otherwise."""
    result: Any
    def __init__(self, message: str, result: Any) -> None: ...


class Scene:
    """A loaded, validated scene (made by load_scene)."""

    @property
    def name(self) -> str:
        """The scene's name."""
    @property
    def description(self) -> str:
        """The scene's one-line description."""
    @property
    def file(self) -> str:
        """The scene file, as given."""
    @property
    def model_file(self) -> str:
        """The MuJoCo model file, resolved relative to the scene file."""
    @property
    def paper_table(self) -> str:
        """The paper's table the scene reproduces (empty: none)."""
    @property
    def duration(self) -> float:
        """Simulated seconds of a run."""
    @property
    def log_interval(self) -> float:
        """Seconds between logged rows."""
    @property
    def voltage_limit(self) -> float:
        """Voltage limit of every motor (V)."""
    @property
    def q0(self) -> _Array:
        """Start joint angles (rad)."""
    @property
    def qdot0(self) -> _Array:
        """Start joint speeds (rad/s)."""
    @property
    def rest_q(self) -> _Array:
        """Rest posture (rad)."""
    @property
    def overrides(self) -> list[str]:
        """The KEY=VALUE assignments applied."""
    @property
    def warnings(self) -> list[str]:
        """Warnings found while loading the scene."""
    @property
    def plugins(self) -> list[str]:
        """Controller plug-ins the scene loads (absolute paths)."""
    @property
    def file_sha256(self) -> str:
        """SHA-256 of the scene file's bytes (hex)."""
    @property
    def model_sha256(self) -> str:
        """SHA-256 of the model file's bytes (hex)."""
    @property
    def joints(self) -> int:
        """Number of actuated joints."""
    @property
    def path_kind(self) -> str:
        """The path's kind ("circle", "rectangle", ...)."""
    @property
    def path_length(self) -> float:
        """The path's length (m)."""
    @property
    def path_speed(self) -> float:
        """The path's speed (m/s)."""
    def reference(self, t: float) -> tuple[_Array, _Array, _Array]:
        """(position, velocity, acceleration) of the path's reference at t (m, m/s, m/s^2)."""


class NominalModel:
    """The nominal arm on its own copy of the model: kinematics, dynamics, motors."""

    def __init__(self, scene: Scene) -> None:
        """The scene's nominal arm (what its controllers get)."""

    @property
    def joints(self) -> int:
        """Number of actuated joints."""
    @property
    def motors(self) -> list[_MotorParams]:
        """Each motor's parameters (Ra, KE, KT, Bm, Jm, gear)."""
    def position(self, q: npt.ArrayLike) -> _Array:
        """End-effector position (m) at joint angles q (rad)."""
    def jacobian(self, q: npt.ArrayLike) -> _Array:
        """3 x n end-effector Jacobian (m/rad)."""
    def inverse_kinematics(self, position: npt.ArrayLike, seed: npt.ArrayLike) -> Optional[_Array]:
        """Joint angles reaching the position, continuing from seed; None if unreachable."""
    def mass_matrix(self, q: npt.ArrayLike) -> _Array:
        """Joint-space inertia M(q), armature included."""
    def bias_forces(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> _Array:
        """c(q, qdot) + g(q) (N m)."""
    def inverse_dynamics(self, q: npt.ArrayLike, qdot: npt.ArrayLike, qddot: npt.ArrayLike,
                         friction_velocity: Optional[npt.ArrayLike] = None) -> _Array:
        """M qddot + c + g + friction (N m); dry friction's sign from friction_velocity if given."""
    def voltages(self, tau: npt.ArrayLike, qdot: npt.ArrayLike) -> _Array:
        """Armature voltages giving joint torques tau at joint speeds qdot (the motors' inverse model)."""


class Setup:
    """What Controller.reset(setup) receives: the task and the nominal model."""

    @property
    def name(self) -> str:
        """The controller's name in this run."""
    @property
    def model(self) -> NominalModel:
        """The nominal model."""
    @property
    def joints(self) -> int:
        """Number of actuated joints."""
    @property
    def voltage_limit(self) -> float:
        """Voltage limit of every motor (V)."""
    @property
    def rest_q(self) -> _Array:
        """Rest posture (rad)."""
    def reference(self, t: float) -> tuple[_Array, _Array, _Array]:
        """(position, velocity, acceleration) of the path at t (m, m/s, m/s^2)."""
    def joint_reference(self, t: float) -> tuple[_Array, _Array, _Array]:
        """(q, qdot, qddot) of the path at t through inverse kinematics, seeded by the last call's q."""


class Controller:
    """Base of controllers written in Python (set sample_time, implement compute)."""

    sample_time: float
    """Seconds between samples (a multiple of the scene's physics step)."""
    setup: Setup
    """The Setup given to reset (set by the base class's reset)."""

    def reset(self, setup: Setup) -> None:
        """Called once before the run; the base class keeps setup."""
    def compute(self, t: float, q: _Array, qdot: _Array) -> npt.ArrayLike:
        """One armature voltage per joint (V) for time t (s), joint angles q (rad) and speeds qdot (rad/s)."""


class Result:
    """One run: series (NumPy arrays by column) and summary (summary.json as a dict)."""

    def __init__(self, raw: Any) -> None:
        """Wraps the core's run result (made by run and compare, not by hand)."""
    @property
    def scene(self) -> str:
        """The scene's name."""
    @property
    def controller(self) -> str:
        """The controller's name."""
    @property
    def complete(self) -> bool:
        """False when the run ended early."""
    @property
    def incomplete_reason(self) -> str:
        """Why the run ended early (empty when complete)."""
    @property
    def columns(self) -> list[str]:
        """The series' column names, in timeseries.csv's order."""
    @property
    def series(self) -> dict[str, _Array]:
        """The logged columns by name (timeseries.csv's)."""
    @property
    def summary(self) -> dict[str, Any]:
        """summary.json as a dict."""
    def save(self, dir: _StrPath) -> None:
        """Writes what `armsim run --out DIR` writes (timeseries.csv, timing.csv, summary.json)."""


class Env:
    """The scene's plant driven by your voltages, Gymnasium-shaped (no Gymnasium needed)."""

    scene: Scene
    """The scene."""
    sample_time: float
    """Seconds each step holds its voltages."""
    observation_size: int
    """Length of an observation: 2 joints + 6."""
    action_size: int
    """Voltages per step: one per joint."""
    voltage_limit: float
    """Voltage limit of every motor (V)."""

    def __init__(self, scene: _SceneLike, sample_time: float = 0.01, duration: Optional[float] = None) -> None:
        """An environment on the scene, `duration` simulated seconds long (default: the scene's)."""
    def reset(self, seed: Optional[int] = None) -> tuple[_Array, dict[str, Any]]:
        """Starts an episode: (observation, info); a seed seeds the sensor noise."""
    def step(self, volts: npt.ArrayLike) -> tuple[_Array, float, bool, bool, dict[str, Any]]:
        """Holds volts for sample_time: (observation, reward, terminated, truncated, info)."""
    @property
    def time(self) -> float:
        """Simulated seconds since reset."""


def version() -> str:
    """armsim's version line: version, git revision, MuJoCo version."""
# Override values are bool, number, str or a list of them (TypeError otherwise); typed Any so that
# the usual **{"a.b": 20, "c.d": [1.2, 1.0]} (a dict[str, object] to mypy) type-checks.
def load_scene(name_or_path: _StrPath, **overrides: Any) -> Scene:
    """The scene of a shipped name or a file, with scene keys changed by dotted name."""
def run(scene: _SceneLike, controller: _ControllerLike = "nmpc", duration: Optional[float] = None) -> Result:
    """Runs one controller on a scene for `duration` simulated seconds (default: the scene's)."""
def compare(scene: _SceneLike, controllers: Iterable[_ControllerLike] = ("nmpc", "ctc"),
            duration: Optional[float] = None, out: Optional[_StrPath] = None, figures: bool = True,
            baseline: Optional[str] = None) -> dict[str, Result]:
    """Runs several controllers on one scene: {name: Result} in order; with out, writes `armsim compare`'s files."""
def league(out: _StrPath, scenes: Optional[Iterable[_StrPath]] = None, controllers: Optional[Iterable[str]] = None,
           duration: Optional[float] = None, jobs: Optional[int] = None,
           with_shipped: bool = False, figures: bool = True, overrides: Optional[dict[str, Any]] = None,
           quiet: bool = True) -> dict[str, Any]:
    """Every controller on every scene, ranked, as `armsim league`: league.json plus table, out, figure."""
def comparison_table(scene: _SceneLike, results: Iterable[Result], baseline: Optional[str] = None) -> str:
    """The Markdown table `armsim compare` prints, for Results of one scene."""
def sweep(spec: _StrPath, out: _StrPath, shard: Optional[str] = None, jobs: Optional[int] = None, resume: bool = False,
          series: bool = False, figures: bool = True, quiet: bool = True) -> dict[str, Any]:
    """A sweep spec's runs, as `armsim sweep`: {out, shard, shards, cases, runs, done_before, complete, merged}."""
def slurm_jobs(spec: _StrPath, out: _StrPath, shards: Optional[int] = None, jobs: Optional[int] = None,
               partition: Optional[str] = None, time: Optional[str] = None, figures: bool = True,
               executable: Optional[_StrPath] = None, quiet: bool = True) -> dict[str, Any]:
    """The sweep's Slurm job scripts, as `armsim sweep --slurm`: {out, shards, array_script, merge_script}."""
def merge(out: _StrPath, figures: bool = True) -> dict[str, Any]:
    """A sweep's shards merged, as `armsim merge`: {out, cases, controllers, incomplete, complete, summary}."""
def bench(out: _StrPath, scenes: Optional[Iterable[_StrPath]] = None, controllers: Optional[Iterable[str]] = None,
          duration: Optional[float] = None, jobs: Optional[int] = None, compare: Optional[_StrPath] = None,
          threshold: float = 10.0, compute_threshold: float = 25.0, overrides: Optional[dict[str, Any]] = None,
          executable: Optional[_StrPath] = None, quiet: bool = True) -> dict[str, Any]:
    """Each run a child `armsim run`, measured, as `armsim bench`: bench.json plus table, comparison, regressed, out."""
def render(scene: _SceneLike, controllers: Iterable[Union[str, Result]] = ("nmpc", "ctc"), out: _StrPath = "armsim.mp4",
           duration: Optional[float] = None, width: int = 1280, height: int = 720, fps: int = 25,
           layout: str = "side-by-side", camera: str = "path", quiet: bool = True) -> _RenderResult:
    """An MP4 of controllers (names simulated, Results replayed) on a scene, as `armsim render`: {path, frames, gl}."""
def render_runs(runs: Iterable[_StrPath], out: _StrPath = "armsim.mp4", duration: Optional[float] = None,
                width: int = 1280, height: int = 720, fps: int = 25, layout: str = "side-by-side", camera: str = "path",
                quiet: bool = True) -> _RenderResult:
    """An MP4 replaying saved run directories, as `armsim render RUN_DIR...`: {path, frames, gl}."""
def train(scene: _SceneLike, out: Optional[_StrPath] = None, seed: Optional[int] = None, epochs: Optional[int] = None,
          excitation: Optional[str] = None, csv_dir: Optional[_StrPath] = None, quiet: bool = True) -> dict[str, Any]:
    """Trains the neural model as `armsim train` does; table1.json plus weights_file, csv_dir, table_text."""
@overload
def controllers(details: Literal[False] = False) -> list[str]:
    """The registered controllers' names."""
@overload
def controllers(details: Literal[True]) -> list[_ControllerEntry]:
    """The registered controllers as dicts with name, summary, plugin."""
@overload
def controllers(details: bool) -> Union[list[str], list[_ControllerEntry]]:
    """The registered controllers' names, or dicts with name, summary, plugin."""
def scenes() -> list[str]:
    """The names of the scenes found (load_scene takes each)."""
def load_plugin(path: _StrPath) -> None:
    """Loads a controller plug-in (a shared library built against armsim::plugin)."""
def allow_scene_plugins(allow: bool = True) -> None:
    """Lets scenes load the shared libraries their `plugins` name (native code; off by default)."""
