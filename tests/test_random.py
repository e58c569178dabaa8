"""The generator helpers: a spawned stream is numpy's own, and leaves the parent alone."""

from __future__ import annotations

import numpy as np

from eigenwalk._random import spawn


def test_spawn_is_numpys_spawn_without_moving_the_parent():
    parent, twin = np.random.default_rng(5), np.random.default_rng(5)
    child = spawn(parent)
    if hasattr(twin, "spawn"):                      # numpy >= 1.25
        np.testing.assert_array_equal(child.random(5), twin.spawn(1)[0].random(5))
    np.testing.assert_array_equal(parent.random(5), np.random.default_rng(5).random(5))
    # a second child of the same parent is another stream again
    again = np.random.default_rng(5)
    assert spawn(again).random() != spawn(again).random()


def test_spawn_from_a_generator_without_a_seed_sequence():
    legacy = np.random.Generator(np.random.MT19937())
    legacy.bit_generator.state = np.random.RandomState(3).get_state(legacy=False)
    child = spawn(legacy)
    assert isinstance(child, np.random.Generator) and 0 <= child.random() < 1
