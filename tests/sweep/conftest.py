"""Shared fixtures of the relay-sweep tests."""

from __future__ import annotations

import pytest


@pytest.fixture
def stub_env(tmp_path, monkeypatch):
    """A clean environment for the stand-in programs of tests/sweep_stub.py (their launch log
    in ``tmp_path/stub.log``, no failure or delay asked for); returns ``tmp_path``."""
    monkeypatch.setenv("STUB_LOG", str(tmp_path / "stub.log"))
    monkeypatch.delenv("STUB_FAIL", raising=False)
    monkeypatch.delenv("STUB_STEP_S", raising=False)
    return tmp_path
