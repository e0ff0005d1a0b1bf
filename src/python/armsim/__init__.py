"""armsim from Python: the same core as the armsim command, so the same scene gives the same bytes.

    import armsim
    scene = armsim.load_scene("circle", **{"controllers.ctc.kp": 20})
    result = armsim.run(scene, controller="ctc", duration=5)
    result.series["dp"]          # NumPy arrays by column name (timeseries.csv's)
    result.summary["mse_after_reach_mm2"]
    result.save("out/ctc")       # what `armsim run` writes

Controllers in Python subclass armsim.Controller; armsim.Env steps the plant by hand. Bad input
raises armsim.InputError (a ValueError) with the command's message, before anything is written.
The experiments (compare, league) are the command's own: the same files, and when a run does not
complete (the plant became unstable) the same outcome: what was written is kept, marked
INCOMPLETE, and armsim.IncompleteError (a RuntimeError carrying the result) is raised where the
command exits 1.
"""
import math as _math
import numbers as _numbers
import os as _os
import shutil as _shutil
import sys as _sys

# Loaded with its symbols global, so that controller plug-ins (load_plugin) resolve against it.
_flags = _sys.getdlopenflags()
_sys.setdlopenflags(_flags | _os.RTLD_GLOBAL)
try:
    from . import _armsim
finally:
    _sys.setdlopenflags(_flags)

import numpy as _np

InputError = _armsim.InputError
Scene = _armsim.Scene
Setup = _armsim.Setup
NominalModel = _armsim.NominalModel

__version__ = _armsim.version().split()[1]

__all__ = ["InputError", "IncompleteError", "Scene", "Setup", "NominalModel", "Controller", "Result", "Env",
           "load_scene", "run", "compare", "comparison_table", "league", "sweep", "slurm_jobs", "merge", "bench",
           "render", "render_runs", "train", "controllers", "scenes", "load_plugin", "allow_scene_plugins",
           "version"]


def version():
    """armsim's version line: version, git revision, MuJoCo version (as `armsim --version`)."""
    return _armsim.version()


def _toml(value, key):
    """A Python value as TOML text, for a KEY=VALUE override (checked by armsim as strictly as a file)."""
    if isinstance(value, (bool, _np.bool_)):
        return "true" if value else "false"
    if isinstance(value, _numbers.Integral):
        return str(int(value))
    if isinstance(value, _numbers.Real):
        v = float(value)
        if _math.isnan(v):
            return "nan"
        if _math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple, _np.ndarray)):
        return "[" + ", ".join(_toml(v, key) for v in value) + "]"
    raise TypeError(f"override {key!r}: {type(value).__name__} is not a TOML value (bool, number, str, list)")


class IncompleteError(RuntimeError):
    """An experiment whose runs did not all complete: its outputs are kept, marked INCOMPLETE, as
    the command keeps them (and exits 1). `result` is what the call would have returned (for
    compare, the runs done so far, the incomplete one last); the message is the command's."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


def _incomplete(reason, result):
    return IncompleteError(f"run-time failure: {reason}", result)


def _unfinished_runs(count, out, result):
    return _incomplete(f"{count} runs did not complete (the plant became unstable; results.csv says "
                       f"which: complete = false); outputs in {out}", result)


def _armsim_command(executable, why):
    """The armsim command a child process or a job runs: `executable`, else $ARMSIM_BINARY, else PATH's."""
    program = executable or _os.environ.get("ARMSIM_BINARY") or _shutil.which("armsim")
    if not program:
        raise InputError(f"executable: {why}: give the armsim command (executable=, $ARMSIM_BINARY) or put it on PATH")
    return _os.fspath(program)


def _assignments(overrides):
    return [f"{k}={_toml(v, k)}" for k, v in (overrides or {}).items()]


def load_scene(name_or_path, **overrides):
    """The scene of a shipped name ("circle") or a file, with scene keys changed by dotted name.

    Keys that are not Python identifiers go through a dict: load_scene("circle",
    **{"controllers.ctc.kp": 20, "plant.ra_scale": [1.2, 1.0, 1.0]}). Every value is checked as
    `armsim run --set` checks it; a bad scene, key or value raises InputError with its message.
    """
    return _armsim.load_scene(_os.fspath(name_or_path), _assignments(overrides))


def _scene(scene):
    return scene if isinstance(scene, Scene) else load_scene(scene)


def _duration(duration):
    return None if duration is None else float(duration)


class Controller:
    """Base of controllers written in Python.

    Set `sample_time` (s, a multiple of the scene's physics step) and implement
    `compute(t, q, qdot) -> volts` (one armature voltage per joint). `reset(setup)` is called once
    before the run with an armsim.Setup: the task (`joint_reference(t)`, `reference(t)`), the
    nominal model (`setup.model`: kinematics, mass matrix, inverse dynamics, the motors' inverse
    model) and the voltage limit. Optional diagnostics: `diagnostic_names()` and `diagnostics()`
    (one float each per sample: the diag_* columns), and `diagnostic_units()` (their units, for
    timeseries.columns.csv and the figures). `name` defaults to the class name.
    """

    sample_time = 0.001

    def reset(self, setup):
        self.setup = setup

    def compute(self, t, q, qdot):
        raise NotImplementedError("a Controller subclass implements compute(t, q, qdot) -> volts")


class Result:
    """One run: `series` (dict of NumPy arrays by column), `summary` (summary.json as a dict)."""

    def __init__(self, raw):
        self._raw = raw
        self._series = None
        self._summary = None

    @property
    def scene(self):
        return self._raw.scene

    @property
    def controller(self):
        return self._raw.controller

    @property
    def complete(self):
        return self._raw.complete

    @property
    def incomplete_reason(self):
        return self._raw.incomplete_reason

    @property
    def columns(self):
        return self._raw.columns

    @property
    def series(self):
        if self._series is None:
            self._series = self._raw.series()
        return self._series

    @property
    def summary(self):
        if self._summary is None:
            self._summary = self._raw.summary()
        return self._summary

    def save(self, dir):
        """Writes what `armsim run --out DIR` writes (timeseries.csv, timing.csv, summary.json)."""
        self._raw.save(_os.fspath(dir))

    def __repr__(self):
        state = "complete" if self.complete else "INCOMPLETE: " + self.incomplete_reason
        return f"<armsim.Result {self.scene} / {self.controller} ({state})>"


def run(scene, controller="nmpc", duration=None):
    """Runs one controller (a registered name or a Controller instance) on a scene (a Scene or a
    name/path); `duration` in simulated seconds (default: the scene's). The GIL is released while
    C++ runs; an exception inside a Python controller ends the run and is raised here."""
    return Result(_armsim.run(_scene(scene), controller, _duration(duration)))


def compare(scene, controllers=("nmpc", "ctc"), duration=None, out=None, figures=True, baseline=None):
    """Runs several controllers on one scene, as `armsim compare`; returns {name: Result} in order.
    With `out`, writes what `armsim compare --out OUT` writes (figures too unless figures=False;
    the table's ratio columns over `baseline` when given, as --baseline). A run that does not
    complete ends the comparison: IncompleteError, whose `result` is the {name: Result} so far."""
    s = _scene(scene)
    raw = _armsim.compare(s, list(controllers), _duration(duration), "" if out is None else _os.fspath(out), figures,
                          baseline or "")
    results = {r.controller: Result(r) for r in raw["runs"]}
    if not raw["complete"]:
        where = f"; outputs so far in {raw['out']} (marked INCOMPLETE)" if raw["out"] else ""
        raise _incomplete(raw["runs"][-1].incomplete_reason + where, results)
    return results


def comparison_table(scene, results, baseline=None):
    """The Markdown table `armsim compare` prints, for Results of one scene (ratio columns over
    `baseline` when given, else the first over the second)."""
    return _armsim.comparison_table(_scene(scene), [r._raw for r in results], baseline or "")


def league(out, scenes=None, controllers=None, duration=None, jobs=None, with_shipped=False, figures=True,
           overrides=None, quiet=True):
    """Every controller on every scene in parallel, ranked per metric, as `armsim league`: writes
    OUT/league.md, OUT/league.json, OUT/figures/ and each run in OUT/<scene>/<controller>/.
    `scenes`: names or files (default: every shipped scene; with_shipped adds them); `controllers`:
    names (default: every registered one but the open-loop `constant`); `overrides`: {key: value}
    applied to every scene (as --set). Returns league.json as a dict plus table (league.md), out
    and figure; IncompleteError (carrying it) if a run did not complete."""
    result = _armsim.league([_os.fspath(s) for s in scenes or []], with_shipped, list(controllers or []),
                            _assignments(overrides), _os.fspath(out), _duration(duration), int(jobs or 0), figures, quiet)
    if not result["complete"]:
        raise _incomplete(f"some runs did not complete (league.md lists them); outputs in {result['out']}", result)
    return result


def sweep(spec, out, shard=None, jobs=None, resume=False, series=False, figures=True, quiet=True):
    """Every controller of a sweep spec (models/sweeps/*.toml) on every case of it, as `armsim sweep`:
    OUT/cases/ (each case's scene and each run's summary; `resume` continues an interrupted sweep),
    then, unsharded, OUT/results.csv, OUT/timing.csv and OUT/report/ (merged). `shard` "I/N" runs
    cases I, I+N, ... only (then merge(out)). Returns {out, shard, shards, cases, runs,
    done_before, complete, merged} (merged: what merge returns, or None for a shard);
    IncompleteError (carrying it) if runs did not complete."""
    result = _armsim.sweep(_os.fspath(spec), _os.fspath(out), shard or "", int(jobs or 0), resume, series, figures, quiet)
    if not result["complete"]:
        raise _unfinished_runs(result["merged"]["incomplete"], _os.fspath(out), result)
    return result


def slurm_jobs(spec, out, shards=None, jobs=None, partition=None, time=None, figures=True, executable=None, quiet=True):
    """The sweep as a Slurm job array, as `armsim sweep SPEC --slurm` writes it (not submitted):
    every case checked, then OUT/sweep.toml, OUT/sweep.json, OUT/slurm/sweep.sbatch (`shards` array
    tasks, default 8, each running one shard with resume on `jobs` CPUs) and OUT/slurm/merge.sbatch.
    `executable`: the armsim the jobs run (default: $ARMSIM_BINARY, else armsim on PATH). Returns
    {out, shards, array_script, merge_script}."""
    return _armsim.slurm_jobs(_os.fspath(spec), _os.fspath(out), int(shards or 0), int(jobs or 0), partition or "",
                              time or "", figures, _armsim_command(executable, "the jobs run the armsim command"), quiet)


def merge(out, figures=True):
    """Combines a sweep's cases (all its shards) into OUT/results.csv, OUT/timing.csv and
    OUT/report/, as `armsim merge`: the same bytes as an unsharded sweep. Returns {out, cases,
    controllers, incomplete, complete, summary}; IncompleteError (carrying it) if runs did not
    complete; RuntimeError naming the runs that are missing."""
    result = _armsim.merge(_os.fspath(out), figures)
    if not result["complete"]:
        raise _unfinished_runs(result["incomplete"], _os.fspath(out), result)
    return result


def bench(out, scenes=None, controllers=None, duration=None, jobs=None, compare=None, threshold=10.0,
          compute_threshold=25.0, overrides=None, executable=None, quiet=True):
    """Every controller on every scene, each run a child `armsim run` measured for its metrics,
    compute per sample, peak memory and wall clock, as `armsim bench`: writes OUT/bench.json,
    OUT/bench.md and each run in OUT/runs/. `controllers` default: every registered one, the
    open-loop `constant` included. With `compare` (an earlier bench.json), OUT/compare.md and
    `regressed` (a tracking metric worse by more than `threshold` %, the median compute slower by
    more than `compute_threshold` %, a run no longer completing: where the command exits 1).
    `executable`: the armsim command (default: $ARMSIM_BINARY, else armsim on PATH). Returns
    bench.json as a dict plus table, comparison, regressed and out; IncompleteError (carrying it)
    if a run did not complete."""
    result = _armsim.bench([_os.fspath(s) for s in scenes or []], list(controllers or []), _assignments(overrides),
                           _os.fspath(out), "" if compare is None else _os.fspath(compare), float(threshold),
                           float(compute_threshold), _duration(duration), int(jobs or 0),
                           _armsim_command(executable, "each run of a bench is a child `armsim run`"), quiet)
    if not result["complete"]:
        raise _incomplete(f"some runs did not complete (bench.md lists them); outputs in {result['out']}", result)
    return result


def render(scene, controllers=("nmpc", "ctc"), out="armsim.mp4", duration=None, width=1280, height=720, fps=25,
           layout="side-by-side", camera="path", quiet=True):
    """An MP4 of controllers on a scene, as `armsim render` makes it (off-screen): registered names
    are simulated; Results of runs on this Scene object are replayed (no simulation, the same frames)."""
    items = [c._raw if isinstance(c, Result) else c for c in controllers]
    return _armsim.render(_scene(scene), items, _os.fspath(out), _duration(duration), width, height, fps,
                          layout, camera, quiet)


def render_runs(runs, out="armsim.mp4", duration=None, width=1280, height=720, fps=25, layout="side-by-side",
                camera="path", quiet=True):
    """An MP4 replaying saved run directories (what `armsim run`, `armsim compare` and Result.save
    write), as `armsim render RUN_DIR...`: no simulation, the runs' own frames; the scene is loaded
    again from the file their summary.json names and must hash as it did then."""
    return _armsim.render_runs([_os.fspath(r) for r in runs], _os.fspath(out), _duration(duration), width, height, fps,
                               layout, camera, quiet)


def train(scene, out=None, seed=None, epochs=None, excitation=None, csv_dir=None, quiet=True):
    """Off-line training of the neural model, as `armsim train` does it: writes the weights
    (`out`, default the scene's [training] weights) and the figure data (table1.csv/json,
    training_trajectory.csv, ... in `csv_dir`, none without it); returns table1.json as a
    dict plus weights_file, csv_dir and table_text (the printed table 1)."""
    return _armsim.train(_scene(scene), "" if out is None else _os.fspath(out),
                         "" if csv_dir is None else _os.fspath(csv_dir), seed, epochs, excitation or "", quiet)


def controllers(details=False):
    """The registered controllers' names (details=True: dicts with name, summary, plugin)."""
    entries = _armsim.controller_entries()
    return entries if details else [e["name"] for e in entries]


def scenes():
    """The names of the scenes found (load_scene takes each)."""
    return [_os.path.splitext(_os.path.basename(f))[0] for f in _armsim.scene_files()]


def load_plugin(path):
    """Loads a controller plug-in (a shared library built against armsim::plugin; examples/cpp/)."""
    _armsim.load_plugin(_os.fspath(path))


def allow_scene_plugins(allow=True):
    """Lets scenes load the shared libraries their `plugins` name (native code; off by default, as
    without --allow-scene-plugins on the command line). load_plugin(path) allows one library alone."""
    _armsim.allow_scene_plugins(bool(allow))


class Env:
    """The scene's plant driven by your voltages, Gymnasium-shaped (no Gymnasium needed).

    reset(seed=None) -> (observation, info); step(volts) -> (observation, reward, terminated,
    truncated, info) after `sample_time` seconds of holding `volts`. observation = [measured q,
    measured qdot, reference position, reference velocity] (rad, rad/s, m, m/s; the scene's
    [sensors] apply), reward = -D_p (the end-effector's distance to the reference, m),
    terminated when the plant became unstable, truncated at the scene's duration. A `seed` seeds
    the scene's sensor noise.
    """

    def __init__(self, scene, sample_time=0.01, duration=None):
        self.scene = _scene(scene)
        self._env = _armsim.Env(self.scene, float(sample_time), _duration(duration))
        self.sample_time = float(sample_time)
        self.observation_size = self._env.observation_size
        self.action_size = self._env.action_size
        self.voltage_limit = self._env.voltage_limit

    def reset(self, seed=None):
        return self._env.reset(seed)

    def step(self, volts):
        return self._env.step(_np.asarray(volts, dtype=float))

    @property
    def time(self):
        return self._env.time
