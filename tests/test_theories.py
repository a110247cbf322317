"""The theory seam: theories registered by name, the engine asking them what differs."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest

import boomkit
from boomkit.deflection import Engine
from boomkit.states import DEFAULT_THEORY, THEORIES
from boomkit.theories import SecondOrder, Theory, register_theory
from boomkit.theories import base as theory_base

Q = np.radians([0.0, 10.0, -20.0, 30.0])
LOAD = boomkit.Load(density=11116, payload=250.0, line_mass=29.5)


@pytest.fixture
def registered() -> Iterator[Callable[[type[Theory]], type[Theory]]]:
    """Register theories for one test, and forget them after it."""
    names: list[str] = []

    def _register(cls: type[Theory]) -> type[Theory]:
        register_theory(cls)
        names.append(cls.name)
        return cls

    yield _register
    for name in names:
        theory_base._REGISTRY.pop(name)


def test_the_built_in_theories_are_registered():
    """THEORIES lists linear and second order; the default is linear."""
    assert tuple(THEORIES) == ("linear", "second-order") and DEFAULT_THEORY == "linear"


def test_a_theory_registered_here_is_accepted_by_name(boom, registered):
    """A trivial subclass registered in a test is known by name to the engine and Boom."""

    @registered
    class Plain(Theory):
        name = "plain-for-test"

    assert "plain-for-test" in THEORIES
    frame_id = boom.boom_model.frame_id(boom.default_frame)
    engine = Engine(boom.boom_model, LOAD, frame_id, theory="plain-for-test")
    assert engine.theory == "plain-for-test" and isinstance(engine.physics, Plain)
    state = boom.pose(Q, load=LOAD, theory="plain-for-test")
    linear = boom.pose(Q, load=LOAD, theory="linear")
    assert state.theory == "plain-for-test"
    np.testing.assert_array_equal(state.endpoint_deflected, linear.endpoint_deflected)


def test_a_renamed_second_order_theory_gives_its_numbers(boom, registered):
    """The engine reads what a theory does from the theory, never from its name."""
    registered(type("Copy", (SecondOrder,), {"name": "second-order-copy"}))
    copy = boom.pose(Q, load=LOAD, theory="second-order-copy")
    second = boom.pose(Q, load=LOAD, theory="second-order")
    assert copy.iterations == second.iterations >= 2
    np.testing.assert_array_equal(copy.endpoint_deflected, second.endpoint_deflected)


def test_a_theory_without_a_name_or_with_a_taken_one_is_refused():
    """Registering a nameless theory, or a second one named linear, is an error."""
    with pytest.raises(boomkit.BoomkitError, match="has no name"):
        register_theory(type("Nameless", (Theory,), {}))
    with pytest.raises(boomkit.BoomkitError, match="already registered"):
        register_theory(type("Other", (Theory,), {"name": "linear"}))
    assert tuple(THEORIES) == ("linear", "second-order")


@pytest.mark.parametrize("j1_deg", [90.0, 89.99])
@pytest.mark.parametrize("density", [5e5, 1e6])
def test_buckling_is_refused_upright_or_not(boom, j1_deg, density):
    """The straight upright boom past buckling is refused as the one 0.01° off it is.

    Exactly upright nothing excites the buckling and the iteration used to converge at
    once (9.5 mm at 1e6 kg/m³); the sideways probe finds it. At 5e5 kg/m³ the boom still
    stands in its own plane but buckles out of it, about its softer axis.
    """
    q = np.radians([0.0, j1_deg, 0.0, 0.0])
    with pytest.raises(boomkit.BoomkitError, match=r"past buckling.*'boom2', carries") as err:
        boom.pose(q, load=boomkit.Load(density=density), theory="second-order")
    assert "\n" not in str(err.value)
    with pytest.raises(boomkit.BoomkitError, match="past buckling"):
        boom.study(q[None], load=boomkit.Load(density=density), theory="second-order")


def test_a_stable_upright_boom_is_not_refused(boom):
    """Below buckling the upright boom and the one 0.01° off it are both computed.

    The leaning one sways a little more (its lean, amplified): 1.09 mm against 0.95 mm.
    """
    load = boomkit.Load(density=1e5)
    up, off = (
        boom.pose(np.radians([0.0, a, 0.0, 0.0]), load=load, theory="second-order")
        for a in (90.0, 89.99)
    )
    assert up.deviation > 9e-4 and abs(up.deviation - off.deviation) < 3e-4
