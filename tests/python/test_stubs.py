"""The type stubs (armsim/__init__.pyi, read with ast) against the module: the same names, the same
members of each class, the same parameters of each function."""
import ast
import builtins
import inspect
import os
import re

import numpy as np
import pytest

import armsim

STUB = os.path.join(os.path.dirname(armsim.__file__), "__init__.pyi")
with open(STUB) as _f:
    TREE = ast.parse(_f.read(), filename=STUB)


def public(name):
    return not name.startswith("_")


def decorators(node):
    return {d.id if isinstance(d, ast.Name) else getattr(d, "attr", None) for d in node.decorator_list}


def definitions(body):
    """{name: [nodes]} of what a module's or class's body defines (several for @overload)."""
    out = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names = [node.name]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names = [node.target.id]
        elif isinstance(node, ast.Assign):
            names = [t.id for t in node.targets if isinstance(t, ast.Name)]
        else:
            continue
        for name in names:
            out.setdefault(name, []).append(node)
    return out


TOP = definitions(TREE.body)
CLASSES = {name: nodes[0] for name, nodes in TOP.items() if public(name) and isinstance(nodes[0], ast.ClassDef)}
FUNCTIONS = {name: nodes for name, nodes in TOP.items() if public(name) and isinstance(nodes[0], ast.FunctionDef)}


def members(cls_node):
    """{name: "method" | "property" | "attribute"} of a stub class."""
    out = {}
    for name, nodes in definitions(cls_node.body).items():
        node = nodes[0]
        if isinstance(node, ast.FunctionDef):
            out[name] = "property" if "property" in decorators(node) else "method"
        else:
            out[name] = "attribute"
    return out


def runtime_public(obj, cls):
    """Public names of obj (a class or an instance of cls) not inherited from outside armsim
    (object, pybind11_object, ValueError, ...)."""
    foreign = set()
    for base in cls.__mro__:
        if not base.__module__.startswith("armsim"):
            foreign |= set(dir(base))
    return {n for n in dir(obj) if public(n) and n not in foreign}


@pytest.fixture(scope="module")
def instances():
    """One object of each class, for the attributes set on instances (Env.scene, Controller.setup)."""
    scene = armsim.load_scene("rectangle")
    box = {}

    class Probe(armsim.Controller):
        def reset(self, setup):
            box["setup"] = setup

        def compute(self, t, q, qdot):
            return np.zeros(len(q))

    result = armsim.run(scene, Probe(), duration=0.002)
    controller = armsim.Controller()
    controller.reset(box["setup"])
    return {"Scene": scene, "Setup": box["setup"], "NominalModel": box["setup"].model, "Controller": controller,
            "Result": result, "Env": armsim.Env(scene, duration=0.1), "InputError": armsim.InputError("x"),
            "IncompleteError": armsim.IncompleteError("x", None)}


def test_py_typed_marks_the_package():
    assert os.path.isfile(os.path.join(os.path.dirname(armsim.__file__), "py.typed"))


def test_the_stub_defines_the_modules_names():
    stub_all = ast.literal_eval(TOP["__all__"][0].value)
    assert stub_all == armsim.__all__
    assert [n for n in armsim.__all__ if n not in TOP] == []
    assert [n for n in TOP if public(n) and not hasattr(armsim, n)] == []
    runtime = {n for n in dir(armsim) if public(n) and not inspect.ismodule(getattr(armsim, n))}
    assert sorted(runtime - set(TOP)) == []


@pytest.mark.parametrize("name", sorted(CLASSES))
def test_stub_classes_are_the_runtime_classes(name):
    cls = getattr(armsim, name)
    assert inspect.isclass(cls)
    for base in CLASSES[name].bases:
        assert isinstance(base, ast.Name), ast.dump(base)
        base_cls = getattr(armsim, base.id, None) or getattr(builtins, base.id)
        assert issubclass(cls, base_cls), f"{name} is no {base.id}"


@pytest.mark.parametrize("name", sorted(CLASSES))
def test_stub_classes_list_the_runtime_members(name, instances):
    cls, obj = getattr(armsim, name), instances[name]
    stub = {n: kind for n, kind in members(CLASSES[name]).items() if public(n)}
    for member, kind in stub.items():
        if kind == "attribute":  # on the class or set on instances
            assert hasattr(obj, member), f"{name}.{member} (stub attribute) is not on the runtime object"
            continue
        assert hasattr(cls, member), f"{name}.{member} (stub {kind}) is not on the runtime class"
        static = inspect.getattr_static(cls, member)
        if kind == "property":
            assert isinstance(static, property), f"{name}.{member} is a property in the stub, not at run time"
        else:
            assert callable(static) and not isinstance(static, property), f"{name}.{member} is no method at run time"
    missing = (runtime_public(cls, cls) | runtime_public(obj, cls)) - set(stub)
    assert sorted(missing) == [], f"{name}: public at run time, not in the stub"


def stub_parameters(fn):
    """The parameter list of a stub def as strings: names, '/', '*', '*args', '**kwargs'."""
    a = fn.args
    out = [p.arg for p in a.posonlyargs] + (["/"] if a.posonlyargs else []) + [p.arg for p in a.args]
    if a.vararg:
        out.append("*" + a.vararg.arg)
    elif a.kwonlyargs:
        out.append("*")
    out += [p.arg for p in a.kwonlyargs]
    if a.kwarg:
        out.append("**" + a.kwarg.arg)
    return out


def stub_with_default(fn):
    a = fn.args
    positional = a.posonlyargs + a.args
    return {p.arg for p in positional[len(positional) - len(a.defaults):]} | \
        {p.arg for p, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None}


def stub_defaults(fn):
    """{name: default} of the parameters whose stub default is a literal (not `...`)."""
    a = fn.args
    positional = a.posonlyargs + a.args
    pairs = list(zip(positional[len(positional) - len(a.defaults):], a.defaults))
    pairs += [(p, d) for p, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
    out = {}
    for p, d in pairs:
        value = ast.literal_eval(d)
        if value is not Ellipsis:
            out[p.arg] = value
    return out


def runtime_parameters(fn):
    out, kinds = [], [p.kind for p in inspect.signature(fn).parameters.values()]
    for i, p in enumerate(inspect.signature(fn).parameters.values()):
        if p.kind == p.VAR_POSITIONAL:
            out.append("*" + p.name)
        elif p.kind == p.VAR_KEYWORD:
            out.append("**" + p.name)
        else:
            if p.kind == p.KEYWORD_ONLY and p.VAR_POSITIONAL not in kinds and p.KEYWORD_ONLY not in kinds[:i]:
                out.append("*")
            out.append(p.name)
        if p.kind == p.POSITIONAL_ONLY and (i + 1 == len(kinds) or kinds[i + 1] != p.POSITIONAL_ONLY):
            out.append("/")
    return out


def split_top_level(text):
    """Splits "a: x[1, 2], b: y = None" at the commas outside brackets."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    return [p.strip() for p in parts + [text[start:]] if p.strip()]


def pybind_signatures(fn):
    """[[(name, has default), ...] per overload] from a pybind11 function's docstring."""
    name = fn.__name__
    sigs = re.findall(rf"^(?:\d+\. )?{re.escape(name)}\((.*)\) -> ", fn.__doc__ or "", re.MULTILINE)
    assert sigs, f"no signature in the docstring of {name}: {fn.__doc__!r}"
    return [[(p.split(":")[0].split("=")[0].strip(), "=" in p) for p in split_top_level(s)] for s in sigs]


def functions():
    """(label, stub def, runtime function) of every function, method and __init__ the stub types."""
    out = []
    for name, nodes in FUNCTIONS.items():
        out += [(name, node, getattr(armsim, name, None)) for node in nodes]
    for cname, cnode in CLASSES.items():
        for name, nodes in definitions(cnode.body).items():
            for node in nodes:
                if isinstance(node, ast.FunctionDef) and "property" not in decorators(node) and \
                        (public(name) or name == "__init__"):
                    out.append((f"{cname}.{name}", node, getattr(getattr(armsim, cname, None), name, None)))
    return out


FUNCTION_CASES = functions()


@pytest.mark.parametrize("label,node,fn", FUNCTION_CASES, ids=[c[0] for c in FUNCTION_CASES])
def test_stub_parameters_are_the_runtime_parameters(label, node, fn):
    assert fn is not None, f"{label} is in the stub, not in the module"
    if inspect.isfunction(fn):  # pure Python: inspect.signature
        assert stub_parameters(node) == runtime_parameters(fn), label
        defaults = {n: p.default for n, p in inspect.signature(fn).parameters.items() if p.default is not p.empty}
        if "overload" not in decorators(node):  # an @overload may leave a default out
            assert stub_with_default(node) == set(defaults), f"{label}: the parameters with defaults"
        for name, value in stub_defaults(node).items():
            assert name in defaults and defaults[name] == value, f"{label}: default of {name}"
    else:  # pybind11: the signature its docstring states
        with_default = stub_with_default(node)
        stub = [(n, n in with_default) for n in stub_parameters(node)]
        assert stub in pybind_signatures(fn), f"{label}: stub {stub}, runtime {pybind_signatures(fn)}"


def test_every_public_function_is_checked():
    """Each function of the module, and each method of each class, has a stub def checked above."""
    checked = {label for label, _, _ in FUNCTION_CASES}
    for name in armsim.__all__:
        obj = getattr(armsim, name)
        if inspect.isfunction(obj):
            assert name in checked
        elif inspect.isclass(obj):
            for member in runtime_public(obj, obj):
                if callable(inspect.getattr_static(obj, member)) and \
                        not isinstance(inspect.getattr_static(obj, member), property):
                    assert f"{name}.{member}" in checked
