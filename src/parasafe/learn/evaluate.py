"""Held-out evaluation of the two FNNs: row-normalised confusion matrices (paper Fig. 7) as PNG
and JSON, accuracy per class.

``classification_report`` is the one place the figures are computed (training stores its
result in model.json); ``evaluate(model_dir)`` writes ``confusion.png`` and
``evaluation.json`` from it, or, given a data set, recomputes them on that data set's held-out
configuration with the NumPy inference the planner runs (``contact.fnn``).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

LABELS = {"clamping": {0: "collision", 1: "clamping"}, "chain": {1: "chain 1", 2: "chain 2", 3: "chain 3"}}
TITLES = {"clamping": "collision vs clamping", "chain": "clamped chain"}


def classification_report(y_true, y_pred, classes) -> dict:
    """Confusion matrix (rows: true class, columns: predicted; scikit-learn's confusion_matrix),
    its row-normalised form, the accuracy per class (the diagonal of the latter, None for a
    class without samples), overall accuracy and scikit-learn's balanced accuracy (the mean
    recall over the classes that have samples)."""
    from sklearn.metrics import accuracy_score, balanced_accuracy_score, confusion_matrix

    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    classes = [int(c) for c in classes]
    cm = confusion_matrix(y_true, y_pred, labels=classes) if y_true.size else np.zeros((len(classes),) * 2, int)
    rows = cm.sum(axis=1, keepdims=True)
    norm = np.divide(cm, rows, out=np.full(cm.shape, np.nan), where=rows > 0)
    per_class = {str(c): (None if rows[i, 0] == 0 else round(float(norm[i, i]), 4)) for i, c in enumerate(classes)}
    balanced = None
    if y_true.size:
        with warnings.catch_warnings():
            # a class predicted but absent from y_true has no recall: scikit-learn leaves it out
            # of the mean, and says so with a warning
            warnings.filterwarnings("ignore", message="y_pred contains classes not in y_true")
            balanced = round(float(balanced_accuracy_score(y_true, y_pred)), 4)
    return {
        "classes": classes,
        "n": int(y_true.size),
        "confusion": cm.tolist(),
        "confusion_normalized": [[None if np.isnan(v) else round(float(v), 4) for v in r] for r in norm],
        "accuracy_per_class": per_class,
        "accuracy": round(float(accuracy_score(y_true, y_pred)), 4) if y_true.size else None,
        "balanced_accuracy": balanced,
    }


def _heldout_probabilities(model_dir: str | Path, dataset):
    """(the classifier, the held-out mask of ``dataset``, its collision/clamping and chain
    probabilities there): the NumPy inference the planner runs (contact.fnn)."""
    from ..contact.features import FEATURE_NAMES
    from ..contact.fnn import load_classifier
    from .dataset import feature_indices

    clf = load_classifier(model_dir)
    test = dataset.config == clf.meta["holdout_configuration"]
    p_clamp, p_chain = clf.predict_proba(dataset.X[test][:, feature_indices(dataset.feature_names, FEATURE_NAMES)])
    return clf, test, p_clamp, p_chain


def heldout_reports(model_dir: str | Path, dataset) -> dict:
    """Both networks' reports on the held-out configuration of ``dataset``, with contact.fnn."""
    clf, test, p_clamp, p_chain = _heldout_probabilities(model_dir, dataset)
    clamping = dataset.clamping[test] == 1
    pred_chain = np.asarray(clf.classes["chain"])[np.argmax(p_chain[clamping], axis=1)]
    return {
        "clamping": classification_report(clamping.astype(int), (p_clamp > 0.5).astype(int), [0, 1]),
        "chain": classification_report(dataset.chain[test][clamping].astype(int), pred_chain, [1, 2, 3]),
    }


DELAY_BINS_MS = (0.0, 0.5, 5.0, 10.0, 20.0, 31.0)  # the detection cycle, then windows after it


def accuracy_by_delay(model_dir: str | Path, dataset) -> list[dict]:
    """The collision/clamping network's balanced accuracy on the held-out configuration of
    ``dataset``, per window of time since the detection (DELAY_BINS_MS): what classifying later
    than the detection cycle would gain."""
    from sklearn.metrics import balanced_accuracy_score

    _, test, p_clamp, _ = _heldout_probabilities(model_dir, dataset)
    y, t_ms = dataset.clamping[test].astype(int), 1e3 * dataset.t_since_detection[test]
    rows = []
    for lo, hi in zip(DELAY_BINS_MS[:-1], DELAY_BINS_MS[1:]):
        sel = (t_ms >= lo - 1e-6) & (t_ms < hi - 1e-6)
        ok = sel.any() and np.unique(y[sel]).size == 2
        acc = round(float(balanced_accuracy_score(y[sel], p_clamp[sel] > 0.5)), 4) if ok else None
        rows.append({"from_ms": lo, "to_ms": hi, "n": int(sel.sum()), "balanced_accuracy": acc})
    return rows


def clampings_touching_one_link(dataset) -> dict:
    """How many of the data set's detected clampings had only one link on the object at the
    detection (from the run records: ``touched_s``, ``detection_s``): a collision of that link
    until the other one touches."""
    one = both = 0
    for r in dataset.metadata.get("runs", []):
        if r.get("kind") != "clamping" or r.get("detection_s") is None or not r.get("touched_s"):
            continue
        n = sum(1 for t in r["touched_s"] if t <= r["detection_s"] + 1e-9)
        one, both = one + (n == 1), both + (n >= 2)
    return {"one_link": one, "both_links": both}


def confusion_figure(reports: dict, path: str | Path, subtitle: str = "") -> Path:
    """Fig. 7 style: one row-normalised confusion matrix per network."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.6 * len(reports), 4.2))
    axes = fig.subplots(1, len(reports), squeeze=False)[0]
    for ax, (name, rep) in zip(axes, reports.items()):
        m = np.array(rep["confusion_normalized"], float)  # None (a class without samples): NaN
        labels = [LABELS[name].get(c, str(c)) for c in rep["classes"]]
        ax.imshow(m, vmin=0, vmax=1, cmap="Blues")
        for (i, j), v in np.ndenumerate(m):
            text = "-" if np.isnan(v) else f"{100 * v:.1f} %"
            ax.text(j, i, text, ha="center", va="center", color="white" if v > 0.6 else "black", fontsize=11)
        ax.set_xticks(range(len(labels)), labels)
        ax.set_yticks(range(len(labels)), labels)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        ax.set_title(
            f"{TITLES.get(name, name)}\n(n = {rep['n']}, balanced acc. {100 * rep['balanced_accuracy']:.1f} %)",
            fontsize=10,
        )
    if subtitle:
        fig.suptitle(subtitle, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def model_meta(model_dir: Path) -> dict:
    """A model directory's model.json (``parasafe train``); FileNotFoundError naming it if it has none."""
    path = model_dir / "model.json"
    if not path.is_file():
        raise FileNotFoundError(f"{model_dir} is not a model directory (no model.json; make one with `parasafe train`)")
    return json.loads(path.read_text())


def _stored_reports(meta: dict) -> dict:
    """Both networks' held-out reports as training stored them in model.json."""
    return {name: meta["networks"][name]["held_out"] for name in ("clamping", "chain")}


def evaluate(model_dir: str | Path, dataset=None, out: str | Path | None = None) -> dict:
    """Write ``confusion.png`` and ``evaluation.json`` (into ``out``, default the model directory):
    the held-out figures stored at training, or recomputed on ``dataset`` (a ContactDataset)."""
    model_dir = Path(model_dir)
    meta = model_meta(model_dir)
    if dataset is not None:
        reports, source = heldout_reports(model_dir, dataset), "recomputed with contact.fnn on the data set given"
    else:
        reports, source = _stored_reports(meta), "stored at training (scikit-learn on the held-out configuration)"
    h = meta["holdout_configuration"]
    names = {c["index"]: c["name"] for c in (meta.get("dataset") or {}).get("configurations") or []}
    out = Path(out) if out is not None else model_dir
    out.mkdir(parents=True, exist_ok=True)
    sub = (
        f"held-out configuration {h} ({names.get(h, '?')}), trained on {meta['train_configurations']}; "
        f"features: {meta['feature_set']}"
    )
    png = confusion_figure(reports, out / "confusion.png", sub)
    result = {
        "model": str(model_dir),
        "source": source,
        "feature_set": meta["feature_set"],
        "holdout_configuration": h,
        "holdout_name": names.get(h),
        "train_configurations": meta["train_configurations"],
        "networks": reports,
        "first_detection_per_run": None
        if dataset is not None
        else {name: rep.get("first_detection_per_run") for name, rep in reports.items()},
        "outer_cv": meta.get("outer_cv"),
        "png": str(png),
    }
    if dataset is not None:
        result["by_time_since_detection"] = accuracy_by_delay(model_dir, dataset)
        result["clampings_at_detection"] = clampings_touching_one_link(dataset)
    (out / "evaluation.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def plot_confusion_from_model(model_dir: str | Path | None, path: str | Path) -> dict:
    """Fig. 7 of a model directory (None: the shipped default model) from its stored held-out
    results, as PNG at ``path``. Returns the figures: ``clamping_accuracy`` and
    ``chain_accuracy`` (fraction of held-out samples classified correctly), their balanced
    forms, the accuracy per class, the held-out configuration."""
    from ..contact.fnn import default_model_dir

    model_dir = Path(default_model_dir() if model_dir is None else model_dir)
    meta = model_meta(model_dir)
    reports = _stored_reports(meta)
    h = meta["holdout_configuration"]
    png = confusion_figure(
        reports,
        path,
        f"held-out configuration {h}, trained on {meta['train_configurations']}; features: {meta['feature_set']}",
    )
    return {
        "png": str(png),
        "holdout_configuration": h,
        "feature_set": meta["feature_set"],
        **{
            f"{name}_{k}": reports[name][k]
            for k in ("accuracy", "balanced_accuracy", "accuracy_per_class")
            for name in reports
        },
    }
