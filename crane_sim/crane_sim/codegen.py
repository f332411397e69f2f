"""Specialized step functions generated from the definitions in :mod:`crane_sim.eom`.

The equations of motion and the winch law are written once, as plain Python functions in
:mod:`crane_sim.eom`. The scalar plant (floats and :mod:`math`) and the batch (numpy arrays
of N scenarios) both run code generated here from those functions' syntax trees, with the
per-plant flags and constants folded in and one RK4 step wrapped around them. Why generate:
a call per term or an ``if`` per optional effect would cost the scalar plant more than the
arithmetic, and a numpy call on a term whose coefficient is zero costs the batch a
microsecond for nothing.

Two folding modes:

* ``exact`` (the scalar plant): only rewrites that give the same bits - substituting the
  flags, evaluating constant subexpressions with the same float operations, ``1.0 * x -> x``,
  inlining, computing loop-invariant subexpressions once, and computing a subexpression
  that occurs twice once (:func:`_common_subexpressions`). The generated code performs
  the very operations, in the very order, that the definition spells out, each at most
  once.
* ``loose`` (the batch): also drops terms with a zero coefficient (``x + 0 * y -> x``),
  which changes at most the sign of a zero result.
"""

from __future__ import annotations

import ast
import copy
import inspect
import itertools
import math
import sys
import textwrap
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple, cast

import numpy as np

__all__ = ["MATH", "NUMPY", "make_loop", "make_step"]

#: The array namespaces a definition is evaluated with (names the definitions call).
MATH: dict[str, Any] = {
    "sin": math.sin,
    "cos": math.cos,
    "sqrt": math.sqrt,
    "minimum": min,
    "maximum": max,
}
NUMPY: dict[str, Any] = {
    "sin": np.sin,
    "cos": np.cos,
    "sqrt": np.sqrt,
    "minimum": np.minimum,
    "maximum": np.maximum,
}

_NUMBER = (int, float, bool)


_TREES: dict[str, ast.Module] = {}


def _function_def(fn: Callable[..., Any]) -> ast.FunctionDef:
    """A fresh syntax tree of the module-level function ``fn``.

    Parsed from the text its module was imported from (``SOURCE``, kept at import), not
    from the file now: an edit on disk must not put other lines under the loaded code.
    """
    if fn.__module__ not in _TREES:
        module = sys.modules[fn.__module__]
        _TREES[fn.__module__] = ast.parse(
            getattr(module, "SOURCE", None) or inspect.getsource(module)
        )
    for node in _TREES[fn.__module__].body:
        if isinstance(node, ast.FunctionDef) and node.name == fn.__name__:
            return ast.parse(ast.unparse(node)).body[0]  # type: ignore[return-value]
    raise ValueError(f"{fn.__qualname__} is not a module-level function of {fn.__module__}")


def _const(node: ast.AST) -> tuple[bool, Any]:
    if isinstance(node, ast.Constant) and isinstance(node.value, _NUMBER):
        return True, node.value
    return False, None


def _is(node: ast.AST, value: float) -> bool:
    ok, v = _const(node)
    return ok and not isinstance(v, bool) and v == value


_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}


class _Fold(ast.NodeTransformer):
    """Substitute constants and simplify (see the module docstring for the two modes)."""

    def __init__(self, consts: Mapping[str, Any], loose: bool) -> None:
        self.consts = dict(consts)
        self.loose = loose

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.consts:
            return ast.copy_location(ast.Constant(self.consts[node.id]), node)
        return node

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        self.generic_visit(node)
        ok, v = _const(node.operand)
        if ok and isinstance(node.op, ast.USub) and not isinstance(v, bool):
            return ast.copy_location(ast.Constant(-v), node)
        if ok and isinstance(node.op, ast.Not):
            return ast.copy_location(ast.Constant(not v), node)
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        left, right, op = node.left, node.right, type(node.op)
        lok, lv = _const(left)
        rok, rv = _const(right)
        numbers = not (isinstance(lv, bool) or isinstance(rv, bool))
        if lok and rok and numbers and op in _BINOPS:  # the same float operation, done now
            return ast.copy_location(ast.Constant(_BINOPS[op](lv, rv)), node)
        # exact for every float, signed zeros included
        if op is ast.Mult and _is(right, 1.0) or op is ast.Div and _is(right, 1.0):
            return left
        if op is ast.Mult and _is(left, 1.0):
            return right
        if op is ast.Sub and isinstance(right, ast.UnaryOp) and isinstance(right.op, ast.USub):
            return ast.copy_location(ast.BinOp(left, ast.Add(), right.operand), node)
        if not self.loose:
            return node
        if op is ast.Mult and (_is(left, 0.0) or _is(right, 0.0)):
            return ast.copy_location(ast.Constant(0.0), node)
        if op is ast.Div and _is(left, 0.0):
            return ast.copy_location(ast.Constant(0.0), node)
        if op in (ast.Add, ast.Sub) and _is(right, 0.0):
            return left
        if op is ast.Add and _is(left, 0.0):
            return right
        if op is ast.Sub and _is(left, 0.0):
            return ast.copy_location(ast.UnaryOp(ast.USub(), right), node)
        return node

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        self.generic_visit(node)
        ok, v = _const(node.test)
        if ok:
            return node.body if v else node.orelse
        return node

    def visit_If(self, node: ast.If) -> Any:
        self.generic_visit(node)
        ok, v = _const(node.test)
        if ok:
            return (node.body if v else node.orelse) or None
        return node


class _Rename(ast.NodeTransformer):
    def __init__(self, mapping: Mapping[str, str]) -> None:
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.AST:
        return ast.copy_location(ast.Name(self.mapping.get(node.id, node.id), node.ctx), node)


def _inline(body: list[ast.stmt], inline: Mapping[str, ast.FunctionDef]) -> list[ast.stmt]:
    """Replace ``name = f(args)`` by f's statements, its locals renamed, for f in ``inline``.

    An inlined function is straight-line code (``if`` allowed) that ends in one ``return``;
    its arguments must be plain names.
    """
    out: list[ast.stmt] = []
    for stmt in body:
        if isinstance(stmt, ast.If):
            stmt.body = _inline(stmt.body, inline)
            stmt.orelse = _inline(stmt.orelse, inline)
        call = stmt.value if isinstance(stmt, ast.Assign) else None
        if not (
            isinstance(call, ast.Call)
            and isinstance(call.func, ast.Name)
            and call.func.id in inline
        ):
            out.append(stmt)
            continue
        fdef = inline[call.func.id]
        params = [a.arg for a in fdef.args.args]
        mapping = {p: a.id for p, a in zip(params, call.args, strict=True)}  # type: ignore[attr-defined]
        local = {
            t.id
            for s in ast.walk(fdef)
            if isinstance(s, ast.Assign)
            for t in s.targets
            if isinstance(t, ast.Name)
        }
        prefix = f"_{fdef.name}_"
        mapping.update({n: prefix + n for n in local})

        fresh = ast.parse(ast.unparse(fdef)).body[0]  # a copy: renamed in place, once per use
        stmts = [_Rename(mapping).visit(s) for s in fresh.body]  # type: ignore[attr-defined]
        stmts = [s for s in stmts if not _is_docstring(s)]
        ret = stmts.pop()
        assert isinstance(ret, ast.Return) and ret.value is not None
        out.extend(_inline(stmts, inline))
        targets = cast(ast.Assign, stmt).targets  # call is set only for an Assign
        out.append(ast.Assign(targets=targets, value=ret.value, lineno=0))
    return out


def _is_docstring(stmt: ast.stmt) -> bool:
    return isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)


def _names(node: ast.AST, ctx: type) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ctx)}


def _flat(items: list[Any]) -> list[ast.stmt]:
    out: list[ast.stmt] = []
    for item in items:
        if isinstance(item, list):
            out.extend(item)
        elif item is not None:
            out.append(item)
    return out


def _simplify(body: list[ast.stmt], fold: _Fold) -> list[ast.stmt]:
    """Fold until stable, carrying each top-level name assigned once to a constant into
    the code that reads it."""
    while True:
        body = _flat([fold.visit(s) for s in body])
        stores: dict[str, int] = {}
        for s in body:
            for n in ast.walk(s):
                if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                    stores[n.id] = stores.get(n.id, 0) + 1
        found = {
            s.targets[0].id: s.value.value
            for s in body
            if isinstance(s, ast.Assign)
            and len(s.targets) == 1
            and isinstance(s.targets[0], ast.Name)
            and stores[s.targets[0].id] == 1
            and isinstance(s.value, ast.Constant)
        }
        if not found:
            return body
        fold.consts.update(found)
        body = [
            s
            for s in body
            if not (
                isinstance(s, ast.Assign)
                and isinstance(s.targets[0], ast.Name)
                and s.targets[0].id in found
            )
        ]


def _drop_dead(body: list[ast.stmt]) -> list[ast.stmt]:
    """Remove assignments to names nothing reads (after folding removed their readers)."""
    while True:
        loaded = set().union(*(_names(s, ast.Load) for s in body))
        keep = [
            s
            for s in body
            if not (
                isinstance(s, ast.Assign)
                and all(isinstance(t, ast.Name) and t.id not in loaded for t in s.targets)
            )
        ]
        if len(keep) == len(body):
            return body
        body = keep


class _Share(ast.NodeTransformer):
    """Replace every subtree dumped as ``key`` by the name ``name``."""

    def __init__(self, key: str, name: str) -> None:
        self.key, self.name = key, name

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        if ast.dump(node) == self.key:
            return ast.copy_location(ast.Name(self.name, ast.Load()), node)
        self.generic_visit(node)
        return node


def _common_subexpressions(body: list[ast.stmt], args: Sequence[str]) -> list[ast.stmt]:
    """Compute each arithmetic subexpression that occurs more than once only once.

    ``sa * sa`` in ``sqrt(1.0 - sa * sa)`` and in ``big_m + sa * sa`` becomes ``_c0 = sa * sa``
    before its first use, read twice. Only subexpressions whose names all keep one value
    through ``body`` (an argument never assigned, or a name assigned once) are shared, and
    only whole subtrees (``a * b * c`` is ``(a * b) * c``), so every result is the very float
    (or array) it was: the same operation on the same operands, done once. Largest first,
    until nothing repeats.
    """
    stores: dict[str, int] = dict.fromkeys(args, 1)
    for stmt in body:
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                stores[n.id] = stores.get(n.id, 0) + 1
    single = {n for n, count in stores.items() if count == 1}
    taken = set(stores).union(*(_names(stmt, ast.Load) for stmt in body))
    counter = itertools.count()
    while True:
        seen: dict[str, list[tuple[int, ast.AST]]] = {}
        for i, stmt in enumerate(body):
            for n in ast.walk(stmt):
                if isinstance(n, ast.BinOp) and all(
                    name in single or name not in stores for name in _names(n, ast.Load)
                ):
                    seen.setdefault(ast.dump(n), []).append((i, n))
        repeated = [uses for uses in seen.values() if len(uses) > 1]
        if not repeated:
            return body
        uses = max(repeated, key=lambda u: (len(list(ast.walk(u[0][1]))), -u[0][0]))
        first, node = uses[0]
        key = ast.dump(node)
        owner = body[first]
        # first met as the whole value of ``d = 2.0 * ld`` (d assigned once): read d later
        reuse = (
            isinstance(owner, ast.Assign)
            and owner.value is node
            and len(owner.targets) == 1
            and isinstance(owner.targets[0], ast.Name)
            and owner.targets[0].id in single
        )
        if reuse:
            name = cast(ast.Name, cast(ast.Assign, owner).targets[0]).id
        else:
            name = next(f"_c{k}" for k in counter if f"_c{k}" not in taken)
            taken.add(name)
            single.add(name)
            stores[name] = 1
        share = _Share(key, name)
        if reuse:  # the owner keeps its value; every other use reads the owner's name
            body = [stmt if i == first else share.visit(stmt) for i, stmt in enumerate(body)]
            continue
        expr = cast(ast.expr, copy.deepcopy(node))
        body = [share.visit(stmt) for stmt in body]
        body.insert(first, ast.Assign(targets=[ast.Name(name, ast.Store())], value=expr, lineno=0))


class _Hoist(ast.NodeTransformer):
    """Replace the largest subexpressions that read only factory parameters by names
    computed once in the factory (the same operations, done once instead of per call)."""

    def __init__(self, invariant: set[str], functions: set[str]) -> None:
        self.invariant = invariant
        self.functions = functions
        self.hoisted: list[tuple[str, str]] = []

    def _is_invariant(self, node: ast.AST) -> bool:
        names = _names(node, ast.Load) - self.functions
        calls = [n for n in ast.walk(node) if isinstance(n, ast.Call)]
        return (
            bool(names)
            and names <= self.invariant
            and all(isinstance(c.func, ast.Name) and c.func.id in ("sqrt",) for c in calls)
        )

    def visit(self, node: ast.AST) -> Any:
        if isinstance(node, ast.BinOp | ast.UnaryOp | ast.Call) and self._is_invariant(node):
            src = ast.unparse(node)
            name = next((n for n, s in self.hoisted if s == src), None)
            if name is None:
                name = f"_inv{len(self.hoisted)}"
                self.hoisted.append((name, src))
            return ast.copy_location(ast.Name(name, ast.Load()), node)
        return super().visit(node)


def _rk4_source(
    pos: Sequence[str],
    vel: Sequence[str],
    args: Sequence[str],
    extra: Sequence[str],
    stage_lines: Callable[[list[str], list[str]], list[str]] | None = None,
) -> list[str]:
    r"""Lines of one classical RK4 step of :math:`\dot q = v,\ \dot v = a(q, v)`.

    ``f(*args, *extra)`` returns the accelerations of ``vel`` in order; each stage is the
    line ``k1_.., = f(..)``, or ``stage_lines(targets, arguments)`` if given. With
    :math:`k_i` the stage accelerations and :math:`v_i` the stage velocities
    (:math:`v_1 = v`, :math:`v_{2,3} = v + \tfrac h2 k_{1,2}`, :math:`v_4 = v + h k_3`),
    the stage positions are :math:`q + \tfrac h2 v_{1,2}` and :math:`q + h v_3`, and

    .. math::

        q \leftarrow q + \tfrac h6 (v_1 + 2(v_2 + v_3) + v_4),\qquad
        v \leftarrow v + \tfrac h6 (k_1 + 2(k_2 + k_3) + k_4).

    A velocity whose stage values nothing reads (neither it nor its position is an argument
    of ``f``) gets none; its position takes the same sum written without them,
    :math:`q + h v + \tfrac{h^2}6 (k_1 + k_2 + k_3)` (``hh6`` = h²/6).
    """

    def call(targets: list[str], arguments: list[str]) -> list[str]:
        return [f"{', '.join(targets)}, = f({', '.join(arguments)})"]

    write = stage_lines or call
    of = dict(zip(pos, vel, strict=True))  # position -> its velocity
    staged = [v for p, v in of.items() if v in args or p in args]
    lines = write([f"k1_{v}" for v in vel], [*args, *extra])
    for i, c in ((2, "h2"), (3, "h2"), (4, "h")):
        lines += [f"{v}_{i} = {v} + {c} * k{i - 1}_{v}" for v in staged]
        prev = {v: v if i == 2 else f"{v}_{i - 1}" for v in staged}
        stage = [f"{a} + {c} * {prev[of[a]]}" if a in of else f"{a}_{i}" for a in args]
        lines += write([f"k{i}_{v}" for v in vel], [*stage, *extra])
    for p, v in of.items():
        if v in staged:
            lines.append(f"{p} = {p} + h6 * ({v} + 2.0 * ({v}_2 + {v}_3) + {v}_4)")
        else:
            lines.append(f"{p} = {p} + h * {v} + hh6 * (k1_{v} + k2_{v} + k3_{v})")
    lines += [f"{v} = {v} + h6 * (k1_{v} + 2.0 * (k2_{v} + k3_{v}) + k4_{v})" for v in vel]
    lines.append(f"return {', '.join([*pos, *vel])}")
    return lines


_CACHE: dict[tuple[Any, ...], tuple[Callable[..., Any], tuple[str, ...], str]] = {}
_counter = itertools.count()


def make_step(
    rhs: Callable[..., Any],
    *,
    pos: Sequence[str],
    vel: Sequence[str],
    flags: Mapping[str, Any],
    values: Mapping[str, Any],
    namespace: Mapping[str, Any],
    inline: Mapping[str, Callable[..., Any]] | None = None,
    loose: bool = False,
    still: Sequence[tuple[str, str]] = (),
) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """One RK4 step of ``rhs``, specialized and compiled (the code cached per specialization).

    Parameters
    ----------
    rhs
        A definition of :mod:`crane_sim.eom`: its positional arguments are positions and
        velocities, its keyword-only ones constants; it returns the accelerations of ``vel``.
    pos, vel
        The integrated positions and their velocities (pairs), in the step's argument order.
    flags
        Names folded in as constants (booleans; in ``loose`` mode also every value of
        ``values`` that is a float exactly 0 or 1).
    values
        Every other constant of ``rhs``, and ``h``, ``h2`` = h/2, ``h6`` = h/6, ``hh6`` =
        h h6 [s, s²]: floats or arrays, bound once per call of this function.
    namespace
        :data:`MATH` or :data:`NUMPY`.
    inline
        ``{name: definition}`` that ``rhs`` calls as ``x = name(args)``, inlined.
    loose
        Drop terms with a zero coefficient (the batch; see the module docstring).
    still
        ``(position, velocity)`` pairs held: the velocity is zero, the position the constant
        ``values[position]``; neither is an argument of the step.

    Returns
    -------
    (step, f)
        ``step(*pos, *vel) -> (*pos, *vel)`` (without the ``still`` pairs) and the
        specialized right-hand side ``f`` it calls.
    """
    folded = dict(flags)
    if loose:
        folded.update(
            {k: float(v) for k, v in values.items() if isinstance(v, float) and v in (0.0, 1.0)}
        )
    folded.update({v: 0.0 for _, v in still})
    key = (
        "step",
        rhs.__qualname__,
        tuple(sorted((k, f.__qualname__) for k, f in (inline or {}).items())),
        tuple(sorted((k, type(v).__name__, v) for k, v in folded.items())),
        tuple(pos),
        tuple(vel),
        loose,
        tuple(still),
        id(namespace),
    )
    if key not in _CACHE:
        spec = _prepare(rhs, pos, vel, folded, inline or {}, loose, {p for p, _ in still}, ())
        _CACHE[key] = _compile_step(spec, namespace)
    factory, params, _src = _CACHE[key]
    step_f: tuple[Callable[..., Any], Callable[..., Any]] = factory(*(values[p] for p in params))
    return step_f


def make_loop(
    rhs: Callable[..., Any],
    *,
    pos: Sequence[str],
    vel: Sequence[str],
    state: Sequence[str],
    record: Sequence[str],
    guard: str,
    flags: Mapping[str, Any],
    plant: Mapping[str, Any],
    per_call: Sequence[str],
    gusts: Sequence[str] = (),
    namespace: Mapping[str, Any] = MATH,
    inline: Mapping[str, Callable[..., Any]] | None = None,
) -> Callable[..., Any]:
    """The scalar plant's loop of RK4 steps of ``rhs``, with the step written inline.

    Exactly the definition's operations (``exact`` mode). Returns ``bind(*per_call)``,
    which returns ``run(n, s, record, cnt, gust_x, gust_y)``: ``n`` steps of ``s`` (the
    state list named ``state``, changed in place); after each step, when the Python
    expression ``guard`` holds, ``constrain(st, k, cnt)`` applies the constraints to the
    state list ``st``; ``record.append`` then takes the values named ``record`` (if
    ``record`` is not None). ``plant`` binds every other name (``constrain``, ``k``, the
    guard's and the definition's constants, ``h``, ``h2``, ``h6``, ``hh6``); ``gusts`` names
    constants to which ``gust_x[i]``, ``gust_y[i]`` are added at step ``i``.
    """
    key = (
        "loop",
        rhs.__qualname__,
        tuple(sorted((k, f.__qualname__) for k, f in (inline or {}).items())),
        tuple(sorted(flags.items())),
        tuple(pos),
        tuple(vel),
        tuple(state),
        tuple(record),
        guard,
        tuple(per_call),
        tuple(gusts),
        id(namespace),
    )
    if key not in _CACHE:
        spec = _prepare(rhs, pos, vel, flags, inline or {}, False, set(), tuple(gusts))
        _CACHE[key] = _compile_loop(spec, state, record, guard, per_call, gusts, namespace)
    factory, params, _src = _CACHE[key]
    bind: Callable[..., Any] = factory(*(plant[p] for p in params))
    return bind


class _Spec(NamedTuple):
    fn_src: str  # the specialized right-hand side, ``def f``
    args: list[str]  # its state arguments (then the extra ones)
    free: list[str]  # the constants it reads
    hoisted: list[tuple[str, str]]  # (name, expression) computed once per binding
    pos: list[str]  # integrated positions and velocities (held pairs removed)
    vel: list[str]
    extra: tuple[str, ...]
    name: str


def _prepare(
    rhs: Callable[..., Any],
    pos: Sequence[str],
    vel: Sequence[str],
    folded: Mapping[str, Any],
    inline: Mapping[str, Callable[..., Any]],
    loose: bool,
    held_pos: set[str],
    extra: tuple[str, ...],
) -> _Spec:
    fdef = _function_def(rhs)
    inl = {name: _function_def(f) for name, f in inline.items()}
    body = _inline([s for s in fdef.body if not _is_docstring(s)], inl)
    fold = _Fold({k: v for k, v in folded.items() if k not in extra}, loose)
    body = _drop_dead(_simplify(body, fold))
    all_args = [a.arg for a in fdef.args.args]
    used = set().union(*(_names(s, ast.Load) for s in body))
    args = [a for a in all_args if a in used and a not in held_pos]
    stored = set().union(*(_names(s, ast.Store) for s in body))
    functions = set(MATH)
    free = sorted(used - set(all_args) - stored - functions - set(extra)) + sorted(held_pos & used)
    ret = body[-1]
    assert isinstance(ret, ast.Return) and isinstance(ret.value, ast.Tuple)
    # a held velocity's acceleration is zero and not integrated: f does not return it
    held_vel = {v for p, v in zip(pos, vel, strict=True) if p in held_pos}
    ret.value.elts = [e for e, v in zip(ret.value.elts, vel, strict=True) if v not in held_vel]
    hoist = _Hoist(set(free), functions)
    body = _common_subexpressions([hoist.visit(s) for s in body], [*args, *extra])
    fn = ast.FunctionDef(
        name="f",
        args=ast.arguments(
            posonlyargs=[],
            args=[ast.arg(a) for a in [*args, *extra]],
            kwonlyargs=[],
            kw_defaults=[],
            defaults=[],
        ),
        body=body,
        decorator_list=[],
        returns=None,
        type_params=[],  # type: ignore[call-arg]  # a 3.12 field; 3.11 keeps it as an attribute
        lineno=0,
    )
    return _Spec(
        fn_src=ast.unparse(ast.fix_missing_locations(fn)),
        args=args,
        free=free,
        hoisted=hoist.hoisted,
        pos=[p for p in pos if p not in held_pos],
        vel=[v for p, v in zip(pos, vel, strict=True) if p not in held_pos],
        extra=extra,
        name=rhs.__name__,
    )


def _exec(src: str, name: str, namespace: Mapping[str, Any]) -> Callable[..., Any]:
    env = dict(namespace)
    filename = f"<crane_sim.codegen {name} #{next(_counter)}>"
    exec(compile(src, filename, "exec"), env)  # the source is generated here
    factory: Callable[..., Any] = env["factory"]
    return factory


def _compile_step(
    spec: _Spec, namespace: Mapping[str, Any]
) -> tuple[Callable[..., Any], tuple[str, ...], str]:
    lines = _rk4_source(spec.pos, spec.vel, spec.args, ())
    params = tuple(dict.fromkeys([*spec.free, "h", "h2", "h6", "hh6"]))
    src = "\n".join(
        [
            f"def factory({', '.join(params)}):",
            *(f"    {n} = {s}" for n, s in spec.hoisted),
            textwrap.indent(spec.fn_src, "    "),
            f"    def step({', '.join([*spec.pos, *spec.vel])}):",
            *(f"        {line}" for line in lines),
            "    return step, f",
        ]
    )
    return _exec(src, spec.name, namespace), params, src


def _inline_stage(spec: _Spec) -> Callable[[list[str], list[str]], list[str]]:
    """A stage writer for :func:`_rk4_source` that runs ``f``'s body inline.

    ``f`` is straight-line code (the flags are folded, :func:`_prepare`): stage ``k2`` binds
    each argument to its stage value (``vx__s2 = vx_2``), runs the body with its own names
    suffixed ``__s2`` and assigns the returned accelerations to ``k2_..``. The floats are
    those of the call; the loop saves four Python calls a step (about a fifth of the
    scalar plant's time at a 10 ms control step).
    """
    fdef = ast.parse(spec.fn_src).body[0]
    assert isinstance(fdef, ast.FunctionDef)
    params = [a.arg for a in fdef.args.args]
    *body, ret = fdef.body
    assert isinstance(ret, ast.Return) and isinstance(ret.value, ast.Tuple)
    results = ret.value.elts
    stored = set().union(*(_names(b, ast.Store) for b in body))
    local = set(params) | stored

    def write(targets: list[str], arguments: list[str]) -> list[str]:
        suffix = "__s" + targets[0].split("_", 1)[0][1:]  # k2_vx -> __s2
        mapping = {n: n + suffix for n in local}
        # An argument that is a plain name the body never assigns is read under that name
        # (no copy ``vx__s1 = vx``): the same floats, a fifth fewer statements a step.
        bound = []
        for n, value in zip(params, arguments, strict=True):
            if value.isidentifier() and n not in stored:
                mapping[n] = value
            else:
                bound.append(f"{n}{suffix} = {value}")
        rename = _Rename(mapping)
        # visit() edits the tree it is given: each stage renames a copy
        return [
            *bound,
            *(ast.unparse(rename.visit(copy.deepcopy(stmt))) for stmt in body),
            *(
                f"{k} = {ast.unparse(rename.visit(copy.deepcopy(value)))}"
                for k, value in zip(targets, results, strict=True)
            ),
        ]

    return write


def _compile_loop(
    spec: _Spec,
    state: Sequence[str],
    record: Sequence[str],
    guard: str,
    per_call: Sequence[str],
    gusts: Sequence[str],
    namespace: Mapping[str, Any],
) -> tuple[Callable[..., Any], tuple[str, ...], str]:
    at_step = [f"{g}_i" for g in gusts]
    lines = _rk4_source(spec.pos, spec.vel, spec.args, at_step, _inline_stage(spec))[:-1]
    guard_names = _names(ast.parse(guard), ast.Load) - set(state) - {"contact"}
    params = tuple(
        dict.fromkeys(
            [
                *(n for n in spec.free if n not in per_call),
                *sorted(guard_names),
                "constrain",
                "k",
                "h",
                "h2",
                "h6",
                "hh6",
            ]
        )
    )
    st = ", ".join(state)
    src = "\n".join(
        [
            f"def factory({', '.join(params)}):",
            f"    def bind({', '.join(per_call)}):",
            *(f"        {n} = {s}" for n, s in spec.hoisted),
            "        def run(n, s, record, cnt, gust_x, gust_y):",
            "            contact = cnt.in_contact",
            f"            {st} = s",
            "            for i in range(n):",
            *(f"                {g}_i = {g} + gust_{'xy'[j]}[i]" for j, g in enumerate(gusts)),
            *(f"                {line}" for line in lines),
            f"                if {guard}:",
            f"                    st = [{st}]",
            "                    constrain(st, k, cnt)",
            f"                    {st} = st",
            "                if record is not None:",
            f"                    record.append(({', '.join(record)}))",
            f"            s[:] = [{st}]",
            "        return run",
            "    return bind",
        ]
    )
    return _exec(src, spec.name, namespace), params, src
