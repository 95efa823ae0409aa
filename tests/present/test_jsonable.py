import json
import math

import numpy as np

from linearity.present import dumps, jsonable


class _Result:
    def to_dict(self):
        return {"LE": np.float64(2.5), "pi": np.arange(3.0)}


def test_numpy_and_non_finite():
    out = jsonable({"a": np.array([[1.0, np.nan], [np.inf, -2.0]]), "b": np.bool_(True),
                    "c": (np.int32(4), 5.0), 7: math.inf})
    assert out == {"a": [[1.0, None], [None, -2.0]], "b": True, "c": [4, 5.0], "7": None}
    assert type(out["c"][0]) is int and type(out["b"]) is bool


def test_objects_with_to_dict_and_strict_json():
    text = dumps({"result": _Result(), "x": float("nan")})
    assert json.loads(text) == {"result": {"LE": 2.5, "pi": [0.0, 1.0, 2.0]}, "x": None}
    assert "NaN" not in text


def test_the_package_name_stays_the_function_after_the_submodule_is_imported():
    import importlib
    import inspect

    importlib.import_module("linearity.present.jsonable")
    from linearity.present import dumps, jsonable
    assert inspect.isfunction(jsonable) and inspect.isfunction(dumps)
    assert jsonable({"x": np.float64(1.5)}) == {"x": 1.5}
