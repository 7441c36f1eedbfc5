#!/usr/bin/python3
"""Predict with a gpcomp model from Python through the C API (c_api.h), standard library only.

    ctypes_predict.py [--library PATH] MODEL_FILE [X1 X2 ...]

Loads libgpcomp_runtime.so (the gpcomp_runtime_shared target; --library, else $GPCOMP_RUNTIME_LIB,
else the system's search path), loads MODEL_FILE, prints the model's inputs and outputs and the
predicted mean and latent variance of every output at the input X (default: all zeros, or, for
the test fixture tests/data/c_api_model.json, a point inside its training region). Exits 1 if
anything fails.
"""
import argparse
import ctypes
import ctypes.util
import math
import os
import sys

GPCOMP_OK = 0
GPCOMP_NON_FINITE_INPUT = 3


def load_library(path):
    if path is None:
        path = os.environ.get("GPCOMP_RUNTIME_LIB") or ctypes.util.find_library("gpcomp_runtime")
    if path is None:
        raise OSError("libgpcomp_runtime not found: pass --library or set GPCOMP_RUNTIME_LIB")
    lib = ctypes.CDLL(path)
    handle = ctypes.c_void_p  # gpcomp_model*, opaque
    double_p = ctypes.POINTER(ctypes.c_double)
    signatures = {
        "gpcomp_model_load": (handle, [ctypes.c_char_p]),
        "gpcomp_model_free": (None, [handle]),
        "gpcomp_last_error": (ctypes.c_char_p, []),
        "gpcomp_status_message": (ctypes.c_char_p, [ctypes.c_int]),
        "gpcomp_input_dim": (ctypes.c_int, [handle]),
        "gpcomp_output_dim": (ctypes.c_int, [handle]),
        "gpcomp_input_name": (ctypes.c_char_p, [handle, ctypes.c_int]),
        "gpcomp_output_name": (ctypes.c_char_p, [handle, ctypes.c_int]),
        "gpcomp_has_variance": (ctypes.c_int, [handle]),
        "gpcomp_predict": (ctypes.c_int, [handle, double_p, double_p, double_p]),
    }
    for name, (restype, argtypes) in signatures.items():
        function = getattr(lib, name)
        function.restype = restype
        function.argtypes = argtypes
    return lib


class Model:
    """A loaded model; use as a context manager so that the handle is freed."""

    def __init__(self, lib, path):
        self.lib = lib
        self.handle = lib.gpcomp_model_load(os.fsencode(path))
        if not self.handle:
            raise RuntimeError(lib.gpcomp_last_error().decode())
        d, m = lib.gpcomp_input_dim(self.handle), lib.gpcomp_output_dim(self.handle)
        self.inputs = [lib.gpcomp_input_name(self.handle, i).decode() for i in range(d)]
        self.outputs = [lib.gpcomp_output_name(self.handle, i).decode() for i in range(m)]
        self.has_variance = bool(lib.gpcomp_has_variance(self.handle))
        # Buffers allocated once and reused by every predict call.
        self._x = (ctypes.c_double * d)()
        self._mean = (ctypes.c_double * m)()
        self._variance = (ctypes.c_double * m)()

    def predict(self, x, with_variance=True):
        """(mean list, variance list or None); raises ValueError with the C API's status text."""
        if len(x) != len(self.inputs):
            raise ValueError(f"expected {len(self.inputs)} inputs, got {len(x)}")
        for i, value in enumerate(x):
            self._x[i] = value
        variance = self._variance if with_variance else None
        status = self.lib.gpcomp_predict(self.handle, self._x, self._mean, variance)
        if status != GPCOMP_OK:
            raise ValueError(f"status {status}: {self.lib.gpcomp_status_message(status).decode()}")
        return list(self._mean), (list(self._variance) if with_variance else None)

    def close(self):
        if self.handle:
            self.lib.gpcomp_model_free(self.handle)
            self.handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", help="path of libgpcomp_runtime.so")
    parser.add_argument("model", help="gpcomp model file (.json or .cbor)")
    parser.add_argument("x", nargs="*", type=float, help="input values, in the model's input order")
    args = parser.parse_args()

    lib = load_library(args.library)
    with Model(lib, args.model) as model:
        print(f"model {args.model}")
        print(f"  inputs  ({len(model.inputs)}): {', '.join(model.inputs)}")
        print(f"  outputs ({len(model.outputs)}): {', '.join(model.outputs)}")
        fixture = model.inputs == ["q", "dq", "u"] and model.outputs == ["tau_a", "tau_b"]
        x = args.x or ([0.3, -0.5, 1.0] if fixture else [0.0] * len(model.inputs))
        mean, variance = model.predict(x, with_variance=model.has_variance)
        print("  at " + ", ".join(f"{n} = {v:g}" for n, v in zip(model.inputs, x)))
        for o, name in enumerate(model.outputs):
            spread = f"  std {math.sqrt(variance[o]):.3g}" if variance is not None else ""
            print(f"    {name:>12s}: mean {mean[o]: .6f}{spread}")
        ok = all(math.isfinite(v) for v in mean) and (variance is None or all(v >= 0.0 for v in variance))
        if fixture and not args.x:
            # The fixture's true functions (see tests/test_c_api.c).
            truth = [math.sin(x[0]) + 0.3 * x[1], 0.5 * x[0] * x[1] - 0.2 * x[2]]
            ok = ok and all(abs(mean[o] - truth[o]) < 0.05 for o in range(2))
            print("    true values: " + ", ".join(f"{t:.6f}" for t in truth))
        # A bad input is answered with a status, not a crash.
        try:
            model.predict([float("nan")] * len(model.inputs))
            ok = False
        except ValueError as e:
            print(f"  NaN input -> {e}")
    # A missing file gives NULL and the error text.
    if lib.gpcomp_model_load(b"/nonexistent/model.json"):
        ok = False
    print(f"  missing file -> {lib.gpcomp_last_error().decode()}")
    if not ok:
        print("ctypes_predict: FAILED", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
