"""Typed messages and the catalogue's layout elements are values: nothing changes one once made
(the checker, the reference model and the codec share them freely)."""
from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

from arcsmm.conformance import protocol
from arcsmm.conformance.protocol import catalog
from arcsmm.conformance.protocol import messages as m


def _dataclasses(module):
    return [obj for _, obj in inspect.getmembers(module, inspect.isclass)
            if dataclasses.is_dataclass(obj) and obj.__module__ == module.__name__]


MESSAGE_CLASSES = _dataclasses(m)
ITEM_CLASSES = [m.VisionPoint, m.Waypoint]      # the NamedTuples a batch carries
LAYOUT_CLASSES = [catalog.Field, catalog.Count, catalog.Vector, catalog.Items, catalog.Rest, catalog.When]


def test_there_are_messages_to_look_at():
    assert len(MESSAGE_CLASSES) >= 30 and m.VisionPoints in MESSAGE_CLASSES


@pytest.mark.parametrize("cls", MESSAGE_CLASSES + LAYOUT_CLASSES, ids=lambda c: c.__name__)
def test_every_message_and_layout_element_is_frozen(cls):
    assert cls.__dataclass_params__.frozen, cls.__name__


@pytest.mark.parametrize("cls", ITEM_CLASSES, ids=lambda c: c.__name__)
def test_every_item_of_a_batch_is_a_tuple(cls):
    assert issubclass(cls, tuple) and m.field_names(cls) == ("pose", "label", "eighth")


def test_the_item_classes_are_every_class_of_the_module_that_is_not_a_dataclass():
    others = [obj for _, obj in inspect.getmembers(m, inspect.isclass)
              if obj.__module__ == m.__name__ and obj not in MESSAGE_CLASSES]
    assert sorted(others, key=lambda c: c.__name__) == ITEM_CLASSES


def test_assigning_to_a_message_raises():
    points = m.VisionPoints(1, (m.VisionPoint((1.0, 2.0, 3.0, 4.0, 5.0, 6.0), 1, 0),))
    with pytest.raises(dataclasses.FrozenInstanceError):
        points.all_sent = 0
    with pytest.raises(AttributeError):
        points.points[0].label = 2


# The one dataclass of the pure core that is not a value: each parse makes its own context and
# brings it up to date in place (codec._live), so that a condition sees the tokens left.
NOT_A_VALUE = {catalog.LayoutContext}
CORE_DATACLASSES = [cls for info in pkgutil.iter_modules(protocol.__path__)
                    for cls in _dataclasses(importlib.import_module(f"{protocol.__name__}.{info.name}"))]


def test_the_core_has_dataclasses_beyond_the_messages():
    names = {cls.__name__ for cls in CORE_DATACLASSES}
    assert {"Oversized", "EulerConvention", "Command", "Profile", "Position", "Call"} <= names


@pytest.mark.parametrize("cls", [c for c in CORE_DATACLASSES if c not in NOT_A_VALUE], ids=lambda c: c.__name__)
def test_every_dataclass_of_the_protocol_core_is_frozen(cls):
    assert cls.__dataclass_params__.frozen, cls.__name__
