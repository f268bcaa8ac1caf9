"""The two FNNs of Algorithm 1 (lines 14-16) at 1 kHz: plain NumPy inference, no scikit-learn.

A model directory (written by ``parasafe train``) holds ``weights.npz`` and ``model.json``.
Per network ("clamping": collision vs clamping, "chain": which chain is clamped) the weights
file has the input scaler (``<net>_mean``, ``<net>_scale``) and the layers (``<net>_W<i>``,
``<net>_b<i>``); the forward pass is that of scikit-learn's MLPClassifier: tanh hidden units,
a logistic output for two classes, softmax for more. The shipped default model is in
``parasafe/data/classifier``.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError
from .classify import FEATURE_NAMES, Classification

MODEL_FORMAT = "parasafe fnn 1"


def default_model_dir() -> Path:
    return Path(str(resources.files("parasafe") / "data" / "classifier"))


class _Network:
    """One MLP, its input scaler folded into the first layer (the same map, fewer operations)."""

    def __init__(self, arrays, name: str, n_layers: int, output: str, classes, columns: np.ndarray):
        try:
            mean, scale = arrays[f"{name}_mean"], arrays[f"{name}_scale"]
            Ws = [np.asarray(arrays[f"{name}_W{i}"], float) for i in range(n_layers)]
            bs = [np.asarray(arrays[f"{name}_b{i}"], float) for i in range(n_layers)]
        except KeyError as exc:
            raise InputError(f"weights of network {name!r} incomplete: no {exc.args[0]}") from None
        if output not in ("logistic", "softmax"):
            raise InputError(f"network {name!r}: unknown output {output!r}")
        self.mean, self.scale = np.asarray(mean, float), np.asarray(scale, float)
        # (z - mean) / scale @ W0 + b0 = z @ (W0 / scale[:, None]) + (b0 - (mean / scale) @ W0)
        W0 = Ws[0] / self.scale[:, None]
        b0 = bs[0] - (self.mean / self.scale) @ Ws[0]
        self.W = [np.ascontiguousarray(W0.T)] + [np.ascontiguousarray(W.T) for W in Ws[1:]]   # (out, in)
        self.b = [b0] + bs[1:]
        self.output = output
        self.classes = np.asarray(classes)
        # which entries of the input vector this network reads (None: the leading n_inputs, as they are)
        columns = np.asarray(columns, int)
        self.columns = None if np.array_equal(columns, np.arange(columns.size)) else columns
        self.n_inputs = self.mean.size
        # preallocated layer outputs: a cycle allocates nothing for the hidden layers
        self._hidden = [(W, b, np.empty(W.shape[0])) for W, b in zip(self.W[:-1], self.b[:-1])]
        self._out = np.empty(self.W[-1].shape[0])
        if output == "logistic" and self.classes.size != 2:
            raise InputError(f"network {name!r}: a logistic output needs two classes, got {classes}")

    def scores(self, z: np.ndarray) -> np.ndarray:
        """Output activations for one input vector z (the leading features; a reused buffer)."""
        h = z[:self.n_inputs] if self.columns is None else z[self.columns]
        for W, b, buf in self._hidden:
            np.dot(W, h, out=buf)
            buf += b
            np.tanh(buf, out=buf)
            h = buf
        np.dot(self.W[-1], h, out=self._out)
        self._out += self.b[-1]
        return self._out

    def proba(self, z: np.ndarray) -> np.ndarray:
        """Class probabilities (n_classes,), ordered as ``classes``."""
        a = self.scores(z)
        if self.output == "logistic":
            p = 1.0 / (1.0 + math.exp(-a[0])) if a[0] > -700.0 else 0.0
            return np.array([1.0 - p, p])
        e = np.exp(a - a.max())
        return e / e.sum()

    def proba_batch(self, Z: np.ndarray) -> np.ndarray:
        """(n, n_classes) for many inputs (evaluation; same arithmetic as ``proba``)."""
        H = Z[:, :self.n_inputs] if self.columns is None else Z[:, self.columns]
        last = len(self.W) - 1
        for i, (W, b) in enumerate(zip(self.W, self.b)):
            H = H @ W.T + b
            if i < last:
                H = np.tanh(H)
        if self.output == "logistic":
            p = 1.0 / (1.0 + np.exp(-H[:, 0]))
            return np.stack([1.0 - p, p], axis=1)
        E = np.exp(H - H.max(axis=1, keepdims=True))
        return E / E.sum(axis=1, keepdims=True)


class FNNClassifier:
    """Collision vs clamping, then the clamped chain, from the features of ``contact_features``.

    ``classify(F_ext, d)`` takes F_ext (3,) and what follows it in the feature vector: d (3,) of
    eq. (16), and, for a model trained on the extended features, the extras after it (the planner
    passes the whole tail). The chain network runs only when the first says clamping, as in
    Algorithm 1; ``classify_both`` always runs both (for the benchmark and logs).
    """

    def __init__(self, model_dir: str | Path):
        model_dir = Path(model_dir)
        meta_path, w_path = model_dir / "model.json", model_dir / "weights.npz"
        if not meta_path.is_file() or not w_path.is_file():
            raise FileNotFoundError(f"{model_dir} is not a classifier model directory (needs model.json and "
                                    "weights.npz, as written by `parasafe train`)")
        meta = json.loads(meta_path.read_text())
        if meta.get("format") != MODEL_FORMAT:
            raise InputError(f"{meta_path}: format {meta.get('format')!r}, expected {MODEL_FORMAT!r}")
        self.meta = meta
        self.model_dir = model_dir
        self.name = f"fnn:{model_dir.name}"
        self.features = {}
        cols = {}
        for key in ("clamping", "chain"):
            names = list(meta["networks"][key]["features"])
            unknown = [f for f in names if f not in FEATURE_NAMES]
            if unknown:
                raise InputError(f"{meta_path}: unknown features {unknown} (this parasafe computes {list(FEATURE_NAMES)})")
            self.features[key] = tuple(names)
            cols[key] = np.array([FEATURE_NAMES.index(f) for f in names])
        # the inputs are the leading part of the contact_features vector both networks need
        self._n_needed = max(3, max(int(c.max()) + 1 for c in cols.values()))
        self.input_names = FEATURE_NAMES[:self._n_needed]
        self._z = np.empty(self._n_needed)
        with np.load(w_path, allow_pickle=False) as arrays:
            nets = {}
            for key in ("clamping", "chain"):
                spec = meta["networks"][key]
                nets[key] = _Network(arrays, key, int(spec["n_layers"]), spec["output"], spec["classes"], cols[key])
                if nets[key].n_inputs != len(self.features[key]):
                    raise InputError(f"{w_path}: network {key!r} has {nets[key].n_inputs} inputs, "
                                     f"model.json lists {len(self.features[key])} features")
        self.clamping_net, self.chain_net = nets["clamping"], nets["chain"]
        self._clamp_label = list(self.clamping_net.classes).index(1)

    def __repr__(self) -> str:
        return f"FNNClassifier({str(self.model_dir)!r}, features={self.meta['feature_set']!r})"

    def _inputs(self, F_ext, d) -> np.ndarray:
        F_ext, d = np.asarray(F_ext, float), np.asarray(d, float)
        if F_ext.shape != (3,) or d.ndim != 1 or 3 + d.size < self._n_needed:
            raise InputError(f"{self.name} needs F_ext (3,) and d with the features {list(self.input_names[3:])} "
                             f"after F_ext; got shapes {F_ext.shape} and {d.shape} (pass the tail of contact_features)")
        z = self._z
        z[:3] = F_ext
        z[3:] = d[:self._n_needed - 3]
        return z

    def classify(self, F_ext, d) -> Classification:
        z = self._inputs(F_ext, d)
        p = self.clamping_net.proba(z)
        p_clamp = float(p[self._clamp_label])
        if p_clamp <= 0.5:
            return Classification(False, None, p_clamp)
        pc = self.chain_net.proba(z)
        return Classification(True, int(self.chain_net.classes[int(np.argmax(pc))]), p_clamp,
                              tuple(pc.tolist()))

    def classify_both(self, F_ext, d) -> Classification:
        z = self._inputs(F_ext, d)
        p_clamp = float(self.clamping_net.proba(z)[self._clamp_label])
        pc = self.chain_net.proba(z)
        chain = int(self.chain_net.classes[int(np.argmax(pc))])
        return Classification(p_clamp > 0.5, chain if p_clamp > 0.5 else None, p_clamp, tuple(pc.tolist()))

    def predict_proba_batch(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_clamping (n,), p_chain (n, 3)) for rows X of the features ``input_names`` (the
        leading columns of contact_features)."""
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[1] < self._n_needed:
            raise InputError(f"{self.name}: X must have the columns {list(self.input_names)}, got shape {X.shape}")
        return self.clamping_net.proba_batch(X)[:, self._clamp_label], self.chain_net.proba_batch(X)


def load_classifier(path: str | Path | None = None) -> FNNClassifier:
    """The FNN classifiers of a model directory, or the shipped default model (``path=None``)."""
    return FNNClassifier(default_model_dir() if path is None else path)
