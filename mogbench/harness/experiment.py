"""An experiment: which methods run on which scenes, in which world, with
which noise and limits. Read from a TOML file (``experiments/*.toml``) and/or
command-line options, the options overriding the file; expanded into one
``EpisodeSpec`` per (method, scene).

TOML keys (all optional)::

    methods = ["sog", "mognet"]          # or "all"
    seeds = 10                           # benchmark scenes 0..9; or [0, 3, 5]; or "0-4"
    split = "benchmark"                  # or "test": scenes/test/split.json (seeds 100-119), or "confirm"
                                         # (scenes/confirm, 200-219); seeds = N takes a split's first N scenes
    conditions = "parallel-jaw"          # or "paper": the reading of the necessary conditions
    scenes = ["path/to/scene.json"]      # instead of seeds; relative to the TOML file
    object_set = "frictional"            # force one set for every method
    backend = "mujoco"
    perception = false
    time_limit_s = 1800.0
    max_attempts = 200
    max_consecutive_failures = 10
    max_consecutive_no_grasp = 3
    workers = 2
    executor = "process"                 # auto, serial, process, ray
    ray_address = "ray://head:10001"
    out = "runs/table2"                  # relative to the current directory
    protocol = "opo"                     # declutter (default), opo, apt, pta (harness.protocols)
    target = [1, 2, 3, 4]                # opo: counts per grasp; apt: one total, e.g. 10
    rounds = 5                           # opo: rounds per scene and target
    [object_sets]                        # per method, default: the paper's (Sec. VII-B)
    sog = "frictional"
    [models]                             # per method: the learned model its scorer loads instead of
    mognet = "mognet-paper"              # its own (a shipped name or a model directory)
    [uncertainty]
    sigma_x = 0.002                      # [m]
    sigma_u_xy = 0.002                   # [m]
    sigma_u_theta_deg = 2.0              # [deg]
    [backend_options]                    # passed to the backend (e.g. cell_config for real)
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from mogbench.backends.base import Uncertainty
from mogbench.errors import ConfigError
from mogbench.harness.declutter import Limits
from mogbench.harness.episode import EpisodeSpec
from mogbench.harness.protocols import Protocol, build_protocol, check_protocol
from mogbench.loading import load_document, load_object, parsing
from mogbench.methods.base import OBJECT_SETS

TOP_KEYS = {"methods", "seeds", "scenes", "object_set", "object_sets", "backend", "backend_options", "perception",
            "time_limit_s", "max_attempts", "max_consecutive_failures", "max_consecutive_no_grasp", "workers",
            "executor", "ray_address", "out", "uncertainty", "name", "description", "split", "conditions",
            "protocol", "target", "rounds", "models"}
UNCERTAINTY_KEYS = {"sigma_x", "sigma_u_xy", "sigma_u_theta_deg"}


@dataclass(frozen=True)
class SceneRef:
    name: str
    path: Path
    seed: int


@dataclass(frozen=True)
class Experiment:
    methods: tuple[str, ...]
    scenes: tuple[SceneRef, ...]
    object_set: str | None = None
    object_sets: Mapping[str, str] = field(default_factory=dict)
    models: Mapping[str, str] = field(default_factory=dict)
    """Per method, the learned model (name or directory) that replaces its own."""
    backend: str = "mujoco"
    backend_options: Mapping = field(default_factory=dict)
    uncertainty: Uncertainty = Uncertainty()
    perception: bool = False
    limits: Limits = Limits()
    workers: int = 1
    executor: str = "auto"
    ray_address: str | None = None
    out: str | None = None
    conditions: str = "parallel-jaw"
    split: str = "benchmark"
    protocol: Protocol = Protocol()

    def object_set_of(self, method: str) -> str:
        from mogbench.methods.registry import get_method

        return self.object_set or self.object_sets.get(method) or get_method(method).object_set

    def episode_specs(self, method: str, progress: bool = False) -> list[EpisodeSpec]:
        from mogbench.scene.format import load_scene

        specs = []
        for ref in self.scenes:
            scene = load_scene(ref.path)
            for task in self.protocol.tasks():
                specs.append(EpisodeSpec(
                    method=method, scene_name=ref.name, seed=ref.seed, scene=scene.to_json(),
                    scene_source=str(ref.path), object_set=self.object_set_of(method), backend=self.backend,
                    backend_options=dict(self.backend_options), uncertainty=self.uncertainty,
                    perception=self.perception, limits=self.limits, conditions=self.conditions,
                    model=self.models.get(method), progress=progress, task=task,
                ))
        return specs


def parse_models(file_value: object, cli_value: object, methods: tuple[str, ...]) -> dict[str, str]:
    """``[models]`` of the file, then ``--model METHOD=MODEL`` options: method
    -> model name or directory. Each method must be in the run and have a
    learned scorer, and each model must load (checked when the run starts)."""
    models: dict[str, str] = {}
    if file_value is not None:
        if not isinstance(file_value, Mapping):
            raise ConfigError(f"models must be a table of method = model, got {file_value!r}")
        for k, v in file_value.items():
            if not isinstance(v, str) or not v.strip():
                raise ConfigError(f"models.{k}: expected a model name or directory, got {v!r}")
            models[str(k)] = v
    for item in cli_value or ():
        method, sep, model = str(item).partition("=")
        if not sep or not method.strip() or not model.strip():
            raise ConfigError(f"--model {item!r}: expected METHOD=MODEL, e.g. mognet=mognet-paper")
        models[method.strip()] = model.strip()
    for method in models:
        if method not in methods:
            raise ConfigError(f"models.{method}: method {method!r} is not in this run ({', '.join(methods)})")
    return models


def parse_seeds(value: object) -> tuple[int, ...]:
    """A count ``10`` (seeds 0..9), a list ``[0, 3]`` / ``"0,3"``, or a range ``"2-5"`` (inclusive)."""
    def bad(why: str) -> ConfigError:
        return ConfigError(f"invalid seed list {value!r}: {why} (give a count like 10, a list like 0,3,5 or a range like 0-4)")

    if isinstance(value, bool):
        raise bad("not a number")
    if isinstance(value, int):
        if value < 1:
            raise bad("the count must be at least 1")
        return tuple(range(value))
    if isinstance(value, str):
        text = value.strip()
        if re.fullmatch(r"\d+", text):
            return parse_seeds(int(text))
        m = re.fullmatch(r"(\d+)\s*-\s*(\d+)", text)
        if m:
            a, b = int(m[1]), int(m[2])
            if b < a:
                raise bad("the range is empty")
            return tuple(range(a, b + 1))
        items = [s.strip() for s in text.split(",")]
        if len(items) < 2 or not all(re.fullmatch(r"\d+", s) for s in items):
            raise bad("not a list of non-negative integers")
        value = [int(s) for s in items]
    if isinstance(value, (list, tuple)):
        if not value or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value):
            raise bad("seeds must be non-negative integers")
        if len(set(value)) != len(value):
            raise bad("a seed is repeated")
        return tuple(value)
    raise bad("not a count or a list")


def benchmark_scenes(seeds: tuple[int, ...]) -> tuple[SceneRef, ...]:
    from mogbench.paths import benchmark_scene_path

    return tuple(SceneRef(benchmark_scene_path(s).stem, benchmark_scene_path(s), s) for s in seeds)


def split_refs(split: str, seeds: object = None) -> tuple[SceneRef, ...]:
    """The scenes of a split (``scene.splits``); ``seeds`` a count takes its
    first N, a list or range picks seeds of the split by value."""
    from mogbench.scene.splits import SPLITS, split_scenes

    if split not in SPLITS:
        raise ConfigError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    scenes = split_scenes(split)
    if seeds is None:
        chosen = scenes
    elif isinstance(seeds, int) or (isinstance(seeds, str) and seeds.strip().isdigit()):
        n = parse_seeds(seeds)
        if len(n) > len(scenes):
            raise ConfigError(f"split {split!r} has {len(scenes)} scenes, {len(n)} asked for")
        chosen = scenes[: len(n)]
    else:
        by_seed = {s.seed: s for s in scenes}
        missing = [s for s in parse_seeds(seeds) if s not in by_seed]
        if missing:
            raise ConfigError(f"seed(s) {missing} are not in split {split!r} "
                              f"(its seeds: {scenes[0].seed}-{scenes[-1].seed})")
        chosen = tuple(by_seed[s] for s in parse_seeds(seeds))
    return tuple(SceneRef(s.path.stem, s.path, s.seed) for s in chosen)


def scene_files(paths: list[str | Path]) -> tuple[SceneRef, ...]:
    from mogbench.errors import MogbenchError

    refs = []
    names: dict[str, Path] = {}
    for k, p in enumerate(paths):
        path = Path(p)
        if path.stem in names:
            raise ConfigError(f"scene files {names[path.stem]} and {path} have the same name {path.stem!r}; "
                              "episode files are named after the scene, rename one")
        names[path.stem] = path
        seed = k
        try:  # a generated scene keeps its generator seed; validation happens in load_scene
            doc = load_document(path, "scene", fmt="json")
            s = doc.get("seed") if isinstance(doc, dict) else None
            if isinstance(s, int) and not isinstance(s, bool) and s >= 0:
                seed = s
        except MogbenchError:
            pass
        refs.append(SceneRef(path.stem, path, seed))
    return tuple(refs)


def load_toml(path: str | Path) -> dict:
    path = Path(path)
    data = load_object(path, "experiment", fmt="toml")
    for key in ("uncertainty", "object_sets", "backend_options"):
        if key in data and not isinstance(data[key], dict):
            raise ConfigError(f"{path}: [{key}] must be a table, got {data[key]!r}")
    unknown = set(data) - TOP_KEYS
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(TOP_KEYS))}")
    unknown = set(data.get("uncertainty", {})) - UNCERTAINTY_KEYS
    if unknown:
        raise ConfigError(f"{path}: unknown [uncertainty] key(s) {', '.join(sorted(unknown))}")
    if "scenes" in data:
        if not isinstance(data["scenes"], list) or not all(isinstance(s, str) for s in data["scenes"]):
            raise ConfigError(f"{path}: scenes must be a list of scene file names")
        data["scenes"] = [str((path.parent / s).resolve()) if not Path(s).is_absolute() else s for s in data["scenes"]]
    data["_source"] = str(path)
    # The file's own values, checked now so that a bad one is named with the file
    # (command-line options, checked when merged, may still override them).
    try:
        with parsing(path, "experiment"):
            _build_experiment({**data, "methods": data.get("methods", "sog")}, {})
    except ConfigError as e:
        raise ConfigError(e.args[0] if e.args[0].startswith(str(path)) else f"{path}: {e}") from None
    return data


def _num(value: object, name: str, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    if value < 0 or (positive and value == 0):
        raise ConfigError(f"{name} must be {'positive' if positive else 'non-negative'}, got {value!r}")
    return float(value)


def _int(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{name} must be a positive integer, got {value!r}")
    return value


def build_experiment(file: Mapping | None, cli: Mapping) -> Experiment:
    """Merge an experiment file (``load_toml``) with command-line values (None = not given)."""
    with parsing((file or {}).get("_source", "<options>"), "experiment"):
        return _build_experiment(file, cli)


def _build_experiment(file: Mapping | None, cli: Mapping) -> Experiment:
    from mogbench.harness.backends import check_backend_name
    from mogbench.methods.registry import resolve_methods

    file = dict(file or {})

    def pick(key: str, default: object = None) -> object:
        v = cli.get(key)
        return v if v is not None else file.get(key, default)

    methods_value = pick("methods")
    if methods_value is None:
        where = f"{file['_source']}: " if file.get("_source") else ""
        raise ConfigError(f"{where}no method given: use --method NAME (or 'all'), or methods = [...] in --config")
    if not isinstance(methods_value, str) and not (
            isinstance(methods_value, (list, tuple)) and all(isinstance(m, str) for m in methods_value)):
        raise ConfigError(f"methods must be a name, 'all' or a list of names, got {methods_value!r}")
    methods = resolve_methods(methods_value)  # type: ignore[arg-type]

    if cli.get("scenes") and cli.get("seeds") is not None:
        raise ConfigError("give either --seeds (benchmark scenes) or --scene files, not both")
    split = str(pick("split", "benchmark"))
    if cli.get("scenes") and cli.get("split") is not None:
        raise ConfigError("give either --split or --scene files, not both")
    if cli.get("scenes"):
        scenes = scene_files(cli["scenes"])
    elif split != "benchmark":
        scenes = split_refs(split, pick("seeds"))
    elif cli.get("seeds") is not None:
        scenes = benchmark_scenes(parse_seeds(cli["seeds"]))
    elif file.get("scenes"):
        scenes = scene_files(file["scenes"])
    else:
        scenes = benchmark_scenes(parse_seeds(file.get("seeds", 10)))

    from mogbench.planning.config import check_conditions

    conditions = check_conditions(pick("conditions", "parallel-jaw"),
                                  "--conditions" if cli.get("conditions") is not None else "conditions")

    object_set = pick("object_set")
    object_sets = dict(file.get("object_sets") or {})
    for where, s in [("object_set", object_set), *((f"object_sets.{k}", v) for k, v in object_sets.items())]:
        if s is not None and s not in OBJECT_SETS:
            raise ConfigError(f"{where}: unknown object set {s!r}; choose {' or '.join(OBJECT_SETS)}")

    models = parse_models(file.get("models"), cli.get("models"), methods)

    unc_file = dict(file.get("uncertainty") or {})
    sx = cli.get("sigma_x", None)
    sxy = cli.get("sigma_u_xy", None)
    sth = cli.get("sigma_u_theta_deg", None)
    uncertainty = Uncertainty(
        sigma_x=_num(sx if sx is not None else unc_file.get("sigma_x", 0.002), "sigma_x", positive=False),
        sigma_u_xy=_num(sxy if sxy is not None else unc_file.get("sigma_u_xy", 0.002), "sigma_u_xy", positive=False),
        sigma_u_theta=math.radians(_num(sth if sth is not None else unc_file.get("sigma_u_theta_deg", 2.0),
                                        "sigma_u_theta_deg", positive=False)),
    )
    defaults = Limits()
    limits = Limits(
        time_limit_s=_num(pick("time_limit_s", defaults.time_limit_s), "time_limit_s"),
        max_attempts=_int(pick("max_attempts", defaults.max_attempts), "max_attempts"),
        max_consecutive_failures=_int(pick("max_consecutive_failures", defaults.max_consecutive_failures),
                                      "max_consecutive_failures"),
        max_consecutive_no_grasp=_int(pick("max_consecutive_no_grasp", defaults.max_consecutive_no_grasp),
                                      "max_consecutive_no_grasp"),
    )
    backend = str(pick("backend", "mujoco"))
    check_backend_name(backend)
    backend_options = {**dict(file.get("backend_options") or {}), **dict(cli.get("backend_options") or {})}
    perception = pick("perception", False)
    if not isinstance(perception, bool):
        raise ConfigError(f"perception must be true or false, got {perception!r}")
    executor = str(pick("executor", "auto"))
    workers = _int(pick("workers", 1), "workers")
    from mogbench.harness.executors import resolve_executor

    resolve_executor(executor, workers)
    protocol = build_protocol(pick("protocol"), pick("target"), pick("rounds"))
    if protocol.name in ("opo", "apt"):
        from mogbench.methods.registry import get_method
        from mogbench.scene.format import load_scene

        check_protocol(protocol, {m: get_method(m) for m in methods},
                       {ref.name: len(load_scene(ref.path).objects) for ref in scenes})
    return Experiment(
        methods=methods, scenes=scenes, object_set=object_set, object_sets=object_sets, models=models,  # type: ignore[arg-type]
        backend=backend, backend_options=backend_options, uncertainty=uncertainty, perception=perception,
        limits=limits, workers=workers, executor=executor, ray_address=pick("ray_address"),  # type: ignore[arg-type]
        out=pick("out"), conditions=conditions, split=split, protocol=protocol,  # type: ignore[arg-type]
    )
