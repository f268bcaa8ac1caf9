"""Training of the two FNNs of Algorithm 1 (paper Sec. III-C, IV-B; docs/classifiers.md): collision
vs clamping on all samples, and which chain is clamped on the clampings.

Each network is a scikit-learn ``Pipeline(StandardScaler, MLPClassifier)`` (tanh, Adam, an L2 term
``alpha``). One configuration is held out for the test; ``GridSearchCV`` chooses the L2 term and
the hidden layers x neurons on the others, split leave-one-configuration-out (``LeaveOneGroupOut``)
and scored by balanced accuracy, on samples balanced (and capped) per configuration; ``select``
refits the smallest network within 0.002 of the best score.

``train(ds, out_dir)`` writes the model directory that ``contact.fnn.load_classifier`` reads:
``weights.npz`` (per network: scaler mean and scale, weight matrices, biases), ``model.json``
(features, classes, architecture, grid-search table, held-out results, how the model was made) and
``weights.bin``, the same weights in the core's file (``contact.fnn.write_core_weights``).
"""

from __future__ import annotations

import contextlib
import json
import time
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..config import json_default
from ..contact.features import FEATURE_NAMES, FEATURE_SETS
from ..contact.fnn import MODEL_FORMAT, NETWORKS, write_core_weights
from ..errors import InputError
from .dataset import ContactDataset, feature_indices
from .evaluate import classification_report


@dataclass(frozen=True)
class TrainSettings:
    features: str = "closing"  # a key of contact.features.FEATURE_SETS (the best measured; README)
    holdout: int | None = None  # configuration held out for the test (None: the last)
    alphas: tuple = (1e-3, 1e-2, 1e-1, 1.0, 10.0)  # L2 terms
    layers: tuple = (1, 3, 5)  # hidden layers
    neurons: tuple = (10, 20, 30)  # neurons per hidden layer
    grid_samples: int = 4000  # balanced training samples per grid-search fit (about; cap)
    final_samples: int = 30000  # balanced training samples of the final fit (about; cap)
    max_iter: int = 300  # Adam epochs (early stopping on 10 % of the training set)
    seed: int = 0
    workers: int | None = None  # GridSearchCV n_jobs (default: all cores, at most 8)

    def __post_init__(self):
        if self.features not in FEATURE_SETS:
            raise InputError(f"features must be one of {', '.join(FEATURE_SETS)}, got {self.features!r}")
        for name in ("alphas", "layers", "neurons"):
            if not getattr(self, name):
                raise InputError(f"the grid needs at least one value of {name}")


GRIDS = {
    "full": {},  # the defaults above
    "quick": {"alphas": (1e-2, 1.0), "layers": (1,), "neurons": (10,)},  # tests, smoke runs: seconds
}


def grid_settings(grid: str = "full", **kw) -> TrainSettings:
    """TrainSettings with the grid ``grid`` ("full" or "quick") and the other fields ``kw``."""
    if grid not in GRIDS:
        raise InputError(f"grid must be one of {', '.join(GRIDS)}, got {grid!r}")
    return TrainSettings(**{**GRIDS[grid], **kw})


@dataclass
class Network:
    """One trained network: the fitted Pipeline(StandardScaler, MLPClassifier) plus the grid it
    was chosen on, the chosen point and its held-out report."""

    name: str
    pipeline: Any  # sklearn.pipeline.Pipeline (scikit-learn ships no type information)
    classes: list
    grid: list = field(default_factory=list)
    best: dict = field(default_factory=dict)
    test: dict = field(default_factory=dict)

    @property
    def scaler(self):
        return self.pipeline["scale"]

    @property
    def mlp(self):
        return self.pipeline["mlp"]


def feature_columns(ds_features, features: str, network: str) -> np.ndarray:
    """Column indices of the inputs of ``network`` in feature set ``features``, in a data set with
    columns ``ds_features``."""
    return feature_indices(ds_features, FEATURE_SETS[features][network])


def balanced_indices(y: np.ndarray, rng: np.random.Generator, cap: int | None = None) -> np.ndarray:
    """Indices of a class-balanced subsample of labels ``y`` (undersampling the larger classes),
    at most ``cap`` in total, sorted."""
    classes, counts = np.unique(y, return_counts=True)
    if classes.size < 2:
        raise InputError(f"a balanced training set needs two or more classes, got only {classes.tolist()}")
    per = int(counts.min())
    if cap is not None:
        per = min(per, max(1, cap // classes.size))
    idx = [rng.choice(np.nonzero(y == c)[0], per, replace=False) for c in classes]
    return np.sort(np.concatenate(idx))


def make_pipeline(settings: TrainSettings, seed: int):
    """Pipeline(StandardScaler, MLPClassifier): tanh hidden units, Adam, early stopping on 10 %
    of the training set; the grid sets ``mlp__alpha`` and ``mlp__hidden_layer_sizes``."""
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    mlp = MLPClassifier(
        activation="tanh",
        solver="adam",
        max_iter=settings.max_iter,
        early_stopping=True,
        validation_fraction=0.1,
        n_iter_no_change=15,
        random_state=seed,
    )
    return Pipeline([("scale", StandardScaler()), ("mlp", mlp)])


def param_grid(settings: TrainSettings) -> dict:
    """The grid of GridSearchCV: every L2 term with every (layers x neurons) architecture."""
    return {
        "mlp__alpha": [float(a) for a in settings.alphas],
        "mlp__hidden_layer_sizes": [(int(n),) * int(la) for la in settings.layers for n in settings.neurons],
    }


def balanced_per_configuration(y: np.ndarray, groups: np.ndarray, rng: np.random.Generator, cap: int) -> np.ndarray:
    """Indices (sorted) of a class-balanced subsample of each configuration, at most ``cap``
    samples per configuration: every configuration is balanced on its own, so a
    leave-one-configuration-out fold trains and validates on balanced sets."""
    idx = []
    for g in np.unique(groups):
        rows = np.flatnonzero(groups == g)
        try:
            idx.append(rows[balanced_indices(y[rows], rng, cap)])
        except InputError as exc:
            raise InputError(f"configuration {int(g)}: {exc}") from None
    return np.sort(np.concatenate(idx))


def grid_search(X, y, groups, settings: TrainSettings, seed: int, progress: str | None = None):
    """GridSearchCV over ``param_grid`` with a leave-one-configuration-out split (groups =
    configuration), scored by balanced accuracy; X, y already balanced per configuration. No
    refit: the final fit (``train_networks``) uses more samples. Returns the fitted search
    (``progress``: a line shown on stderr while it runs)."""
    from rich.console import Console
    from sklearn.model_selection import GridSearchCV, LeaveOneGroupOut, ParameterGrid

    from ..experiments.batch import default_workers

    if np.unique(groups).size < 2:
        raise InputError("the grid search needs samples of at least two training configurations")
    search = GridSearchCV(
        make_pipeline(settings, seed),
        param_grid(settings),
        scoring="balanced_accuracy",
        cv=LeaveOneGroupOut(),
        n_jobs=settings.workers or default_workers(),
        refit=False,
        error_score="raise",
    )
    status = (
        contextlib.nullcontext()
        if progress is None
        else Console(stderr=True).status(
            f"{progress}: {len(ParameterGrid(search.param_grid))} candidates x {np.unique(groups).size} folds"
        )
    )
    with _no_convergence_warnings(), status:
        search.fit(X, y, groups=groups)
    return search


def _no_convergence_warnings():
    """Early stopping ends most fits; the rest stop at max_iter, which the grid accepts: no warning
    (scikit-learn >= 1.7 passes this filter on to its joblib workers)."""
    from sklearn.exceptions import ConvergenceWarning

    return warnings.catch_warnings(action="ignore", category=ConvergenceWarning)


def grid_table(search) -> list[dict]:
    """One row per grid point of a fitted search's ``cv_results_``: layers, neurons, alpha,
    score (mean balanced accuracy over the held-out configurations), fold_scores, fit_s (s,
    all folds)."""
    r = search.cv_results_
    n_folds = search.n_splits_
    rows = []
    for k, params in enumerate(r["params"]):
        sizes = params["mlp__hidden_layer_sizes"]
        rows.append(
            {
                "layers": len(sizes),
                "neurons": int(sizes[0]),
                "alpha": float(params["mlp__alpha"]),
                "score": float(r["mean_test_score"][k]),
                "fold_scores": [float(r[f"split{i}_test_score"][k]) for i in range(n_folds)],
                "fit_s": round(float(r["mean_fit_time"][k] + r["mean_score_time"][k]) * n_folds, 2),
            }
        )
    return rows


def select(grid: list[dict], tolerance: float = 0.002) -> dict:
    """The row of ``grid_table`` to refit: among scores within ``tolerance`` of the best, the
    smallest network (fewest weights), then the strongest L2 term."""
    top = max(g["score"] for g in grid)
    near = [g for g in grid if g["score"] >= top - tolerance]
    return min(near, key=lambda g: (g["layers"] * g["neurons"] ** 2, -g["alpha"]))


def fit_network(X: np.ndarray, y: np.ndarray, best: dict, settings: TrainSettings, seed: int):
    """The pipeline with the grid point ``best`` (a row of grid_table) fitted on X, y."""
    pipe = make_pipeline(settings, seed).set_params(
        mlp__alpha=best["alpha"], mlp__hidden_layer_sizes=(best["neurons"],) * best["layers"]
    )
    with _no_convergence_warnings():
        return pipe.fit(X, y)


def split_holdout(ds: ContactDataset, holdout: int | None) -> tuple[np.ndarray, int]:
    configs = np.unique(ds.config)
    if configs.size < 2:
        raise InputError(
            "training and test on different configurations needs two or more configurations "
            f"in the data set, got {configs.tolist()}"
        )
    h = int(configs.max()) if holdout is None else int(holdout)
    if h not in configs:
        raise InputError(f"holdout configuration {h} is not in the data set (configurations {configs.tolist()})")
    return ds.config == h, h


def train_networks(
    ds: ContactDataset, settings: TrainSettings = TrainSettings(), show: bool = True
) -> tuple[dict[str, Network], dict]:
    """Grid search, final fit and held-out test of both networks. Returns (networks, info)."""
    test, h = split_holdout(ds, settings.holdout)
    t0 = time.perf_counter()
    nets = {name: _train_network(ds, name, test, h, settings, show) for name in NETWORKS}
    info = {
        "features": {k: list(v) for k, v in FEATURE_SETS[settings.features].items()},
        "feature_set": settings.features,
        "holdout_configuration": h,
        "train_configurations": sorted(int(c) for c in np.unique(ds.config[~test])),
        "train_wall_s": round(time.perf_counter() - t0, 1),
        "settings": asdict(settings),
    }
    return nets, info


def _train_network(ds: ContactDataset, name: str, test: np.ndarray, h: int, settings: TrainSettings, show: bool):
    """Network ``name`` (of NETWORKS) chosen by the grid search on the configurations outside
    ``test``, refitted, and its report on ``test`` (the configuration ``h``)."""
    X = ds.X[:, feature_columns(ds.feature_names, settings.features, name)]
    if name == "clamping":
        on, y = np.ones(len(ds), bool), ds.clamping.astype(int)
    else:  # the chain network learns on the clampings
        on, y = ds.clamping == 1, ds.chain.astype(int)
    sel_tr, sel_te = ~test & on, test & on
    if not sel_te.any():
        raise InputError(f"the held-out configuration {h} has no samples for the {name} network")
    Xtr, ytr, gtr = X[sel_tr], y[sel_tr], ds.config[sel_tr]
    n_train = np.unique(gtr).size
    # balanced per configuration before the search; capped so that a fold's fit (all but one
    # training configuration) sees about grid_samples, the final fit about final_samples
    k = NETWORKS.index(name)
    sel = balanced_per_configuration(
        ytr, gtr, np.random.default_rng([settings.seed, k]), settings.grid_samples // max(1, n_train - 1)
    )
    search = grid_search(
        Xtr[sel], ytr[sel], gtr[sel], settings, settings.seed, f"grid search: {name} network" if show else None
    )
    grid = grid_table(search)
    best = select(grid)
    sel = balanced_per_configuration(
        ytr, gtr, np.random.default_rng([settings.seed, 99, k]), settings.final_samples // n_train
    )
    pipe = fit_network(Xtr[sel], ytr[sel], best, settings, settings.seed)
    classes = [int(c) for c in pipe.classes_]
    pred = pipe.predict(X[sel_te])
    report = classification_report(y[sel_te], pred, classes)
    first = ds.first[sel_te] == 1  # the first detection cycle of each held-out run: what the planner classifies
    report["first_detection_per_run"] = classification_report(y[sel_te][first], pred[first], classes)
    report["accuracy_per_body"] = _per_body(ds, sel_te, y, pred)
    selected = {**best, "train_samples": int(sel.size), "epochs": int(pipe["mlp"].n_iter_)}
    return Network(name, pipe, classes, grid, selected, report)


def _per_body(ds, sel_te, y, pred) -> dict:
    """Accuracy on the held-out samples of each body (the clamped elbows for the clampings)."""
    bodies = ds.metadata.get("bodies", [])
    b = ds.body[sel_te]
    ok = y[sel_te] == pred
    return {(bodies[i] if i < len(bodies) else str(i)): round(float(ok[b == i].mean()), 4) for i in np.unique(b)}


def outer_cross_validation(ds: ContactDataset, settings: TrainSettings = TrainSettings(), show: bool = True) -> dict:
    """Nested leave-one-configuration-out: for every configuration, the whole procedure (grid
    search on the others, final fit) and its test on that configuration. Costs one training per
    configuration; says how much the held-out figures depend on which configuration is held out."""
    folds = {}
    for h in np.unique(ds.config):
        nets, _ = train_networks(ds, replace(settings, holdout=int(h)), show=show)
        folds[str(int(h))] = {
            name: {
                "balanced_accuracy": n.test["balanced_accuracy"],
                "accuracy": n.test["accuracy"],
                "accuracy_per_class": n.test["accuracy_per_class"],
                "first_detection_accuracy": n.test["first_detection_per_run"]["accuracy"],
                "selected": {k: n.best[k] for k in ("layers", "neurons", "alpha", "score")},
            }
            for name, n in nets.items()
        }
    mean = {
        name: {
            k: round(float(np.mean([f[name][k] for f in folds.values()])), 4)
            for k in ("balanced_accuracy", "accuracy", "first_detection_accuracy")
        }
        for name in NETWORKS
    }
    low = {name: round(float(min(f[name]["balanced_accuracy"] for f in folds.values())), 4) for name in NETWORKS}
    return {"feature_set": settings.features, "folds": folds, "mean": mean, "worst_balanced_accuracy": low}


# what model.json keeps of the data set's metadata: how the data set was made
_DATASET_KEYS = (
    "format",
    "parasafe_version",
    "size",
    "seed",
    "n_samples",
    "generation_wall_s",
    "configurations",
    "parameters",
    "file",
)


def export(
    nets: dict[str, Network],
    info: dict,
    out_dir: str | Path,
    dataset_meta: dict | None = None,
    command: str | None = None,
) -> Path:
    """Write weights.npz, model.json and weights.bin (the core's file) of a model directory."""
    import parasafe

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    arrays = {}
    networks = {}
    for name, n in nets.items():
        arrays[f"{name}_mean"] = n.scaler.mean_
        arrays[f"{name}_scale"] = n.scaler.scale_
        for i, (W, b) in enumerate(zip(n.mlp.coefs_, n.mlp.intercepts_)):
            arrays[f"{name}_W{i}"] = W
            arrays[f"{name}_b{i}"] = b
        networks[name] = {
            "features": info["features"][name],
            "classes": n.classes,
            "hidden_layer_sizes": list(n.mlp.hidden_layer_sizes),
            "activation": n.mlp.activation,
            "output": n.mlp.out_activation_,
            "n_layers": len(n.mlp.coefs_),
            "alpha": n.best["alpha"],
            "selected": n.best,
            "held_out": n.test,
            "grid": n.grid,
        }
    np.savez(out / "weights.npz", **arrays)
    meta = {
        "format": MODEL_FORMAT,
        "parasafe_version": parasafe.__version__,
        "feature_set": info["feature_set"],
        "all_feature_names": list(FEATURE_NAMES),
        "networks": networks,
        "holdout_configuration": info["holdout_configuration"],
        "train_configurations": info["train_configurations"],
        "train_wall_s": info["train_wall_s"],
        "train_settings": info["settings"],
        "command": command,
        "outer_cv": info.get("outer_cv"),
    }
    if dataset_meta is not None:
        meta["dataset"] = {k: dataset_meta.get(k) for k in _DATASET_KEYS}
    (out / "model.json").write_text(json.dumps(meta, indent=1, default=json_default) + "\n")
    write_core_weights(out)
    return out


def train(
    ds: ContactDataset,
    out_dir: str | Path,
    settings: TrainSettings = TrainSettings(),
    show: bool = True,
    command: str | None = None,
    outer_cv: bool = False,
) -> tuple[Path, dict[str, Network]]:
    """Train both networks on ``ds`` and write the model directory ``out_dir`` (with
    ``outer_cv``, also the nested leave-one-configuration-out figures, in model.json)."""
    nets, info = train_networks(ds, settings, show)
    if outer_cv:
        info["outer_cv"] = outer_cross_validation(ds, settings, show)
    return export(nets, info, out_dir, ds.metadata, command), nets
