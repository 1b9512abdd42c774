"""Shared fixtures: vehicle specs and models are loaded once per test session."""
from __future__ import annotations

import functools

import pytest

from tests.recordings import scripted, square_log  # noqa: F401  (session fixtures)
from vehicles import load_vehicle, make_model

MULTIROTORS = ("quad-x", "quad-plus", "hexa-x", "hexa-plus", "y6", "mini-quad")
SYMMETRIC = ("quad-x", "quad-plus", "hexa-x", "hexa-plus", "mini-quad")


@functools.lru_cache(maxsize=None)
def spec_of(name: str):
    return load_vehicle(name)


@functools.lru_cache(maxsize=None)
def model_of(name: str):
    return make_model(spec_of(name))


@pytest.fixture(params=MULTIROTORS)
def multirotor_name(request) -> str:
    return request.param
