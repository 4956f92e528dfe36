"""Ctrl-C held back while the main thread touches the locks it shares with worker threads, and stop requests
(Ctrl-C, SIGTERM) that are never lost, also where CPython swallows the KeyboardInterrupt their handler raises."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
import weakref
from concurrent.futures import ThreadPoolExecutor

import pytest
import typer

from comfortkit.cli import app as cli
from comfortkit.runtime import interrupts
from comfortkit.runtime.writing import atomic_path

STOPS = (signal.SIGINT, signal.SIGTERM)


@pytest.fixture
def handler():
    """SIGINT and SIGTERM handled as `comfort` handles them, for the test's duration; the stop request consumed
    after it."""
    previous = {signum: signal.signal(signum, interrupts.interrupt) for signum in STOPS}
    yield
    for signum, handled in previous.items():
        signal.signal(signum, handled)
    interrupts.consume()


@pytest.fixture
def unraisable(monkeypatch) -> list:
    """The exceptions CPython reports as unraisable ("Exception ignored in ...") during the test."""
    ignored = []
    monkeypatch.setattr(sys, "unraisablehook", ignored.append)
    return ignored


class Figure:
    """Stands for a matplotlib object whose clean-up runs when it is collected."""


class Collected:
    """An object whose ``__del__`` receives ``signum``."""

    def __init__(self, signum: int):
        self.signum = signum

    def __del__(self):
        signal.raise_signal(self.signum)


def in_a_finaliser(signum: int) -> None:
    """``signum`` arrives while a weakref finaliser runs (matplotlib's clean-up does): CPython reports the handler's
    KeyboardInterrupt as unraisable and goes on. ``raise_signal`` runs the handler before it returns."""
    figure = Figure()
    weakref.finalize(figure, signal.raise_signal, signum)
    del figure


def in_del(signum: int) -> None:
    """``signum`` arrives while ``__del__`` runs, which CPython also runs with its exceptions ignored."""
    Collected(signum)


LANDINGS = [pytest.param(in_a_finaliser, id="weakref-finaliser"), pytest.param(in_del, id="__del__")]


def test_ctrl_c_inside_deferred_is_raised_as_the_block_ends(handler):
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler has run by now
            reached.append("the rest of the block")
    assert reached == ["the rest of the block"]
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)  # outside a deferred block: raised at once


def test_as_completed_yields_every_future_and_lets_ctrl_c_through_between_waits(handler):
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(time.sleep, s) for s in (0.3, 0.0, 0.1)]
        assert set(interrupts.as_completed(futures)) == set(futures)
        slow = pool.submit(time.sleep, 3.0)
        started = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            signal.setitimer(signal.ITIMER_REAL, 0.3)
            previous = signal.signal(signal.SIGALRM, lambda signum, frame: os.kill(os.getpid(), signal.SIGINT))
            try:
                list(interrupts.as_completed([slow]))
            finally:
                signal.signal(signal.SIGALRM, previous)
        assert time.monotonic() - started < 0.3 + 2 * interrupts.POLL_S, "Ctrl-C waited for the Future"


def test_deferred_on_a_worker_thread_does_not_hold_back_the_main_threads_ctrl_c(handler):
    inside, leave = threading.Event(), threading.Event()

    def worker_block():
        with interrupts.deferred():
            inside.set()
            leave.wait(5)

    with ThreadPoolExecutor(1) as pool:
        running = pool.submit(worker_block)
        inside.wait(5)
        try:
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1)  # the worker is inside deferred(), the main thread is not: raised at once
        finally:
            leave.set()
        running.result()


@pytest.mark.parametrize("land", LANDINGS)
def test_a_swallowed_stop_request_is_raised_at_the_next_safe_point(handler, unraisable, land):
    land(signal.SIGTERM)
    assert [u.exc_type for u in unraisable] == [KeyboardInterrupt], "CPython swallowed the handler's exception"
    with ThreadPoolExecutor(1) as pool:
        pool.submit(interrupts.check).result()  # a worker thread leaves it to the main thread
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.deferred():
            reached.append("the block")
    assert reached == ["the block"]
    with pytest.raises(KeyboardInterrupt):
        interrupts.check()
    assert interrupts.consume() == signal.SIGTERM
    interrupts.check()  # consumed by the top level: nothing left to raise
    with interrupts.deferred():
        pass


def test_a_swallowed_stop_request_keeps_the_output_being_written_from_its_final_name(handler, unraisable, tmp_path):
    target = tmp_path / "summary.json"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as temporary:
            temporary.write_text("{}")
            in_a_finaliser(signal.SIGINT)
    assert unraisable and not list(tmp_path.iterdir()), "neither the output nor its temporary is left"
    assert interrupts.consume() == signal.SIGINT


def test_a_ctrl_c_on_its_way_up_is_not_raised_again_in_the_clean_up(handler):
    cleaned = []
    with pytest.raises(KeyboardInterrupt) as raised:
        try:
            signal.raise_signal(signal.SIGINT)
        finally:
            with interrupts.deferred():  # a safe point, yet the request is already being delivered
                pass
            cleaned.append("after the safe point")
    assert cleaned == ["after the safe point"] and raised.value.__context__ is None


def test_the_commands_unraisable_hook_reports_anything_but_a_stop_requests_keyboardinterrupt(
    handler, monkeypatch, capsys
):
    monkeypatch.setattr(sys, "unraisablehook", interrupts.unraisable_hook)
    in_a_finaliser(signal.SIGTERM)
    weakref.finalize(Figure(), int, "not a number")
    reported = capsys.readouterr().err
    assert "ValueError" in reported and "KeyboardInterrupt" not in reported


def test_sigterm_outranks_ctrl_c(handler):
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGINT):
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signum)
    assert interrupts.consume() == signal.SIGTERM


@pytest.fixture
def comfort(monkeypatch):
    """``cli.main()`` running one command of the test's as its app, as in a fresh process (SIGINT at Python's
    default handler, whatever an earlier test in this process left); its exit status. The signal handlers and the
    unraisable hook it installs are put back after the test."""
    previous = {signum: signal.getsignal(signum) for signum in STOPS}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)
    monkeypatch.setattr(cli, "quiet_libraries", lambda: None)
    monkeypatch.setattr(sys, "argv", ["comfort"])

    def run(command) -> int:
        app = typer.Typer()
        app.command()(command)
        monkeypatch.setattr(cli, "app", app)
        try:
            cli.main()
        except SystemExit as exit:
            return exit.code
        return 0

    yield run
    for signum, handled in previous.items():
        signal.signal(signum, handled)
    interrupts.consume()


@pytest.mark.parametrize("land", LANDINGS)
@pytest.mark.parametrize(
    ("signum", "status"),
    [pytest.param(signal.SIGINT, 130, id="sigint"), pytest.param(signal.SIGTERM, 143, id="sigterm")],
)
def test_the_command_line_stops_with_the_signals_status_after_a_swallowed_request(
    comfort, capsys, land, signum, status
):
    finished = []

    def command():
        land(signum)  # the command's last step: no safe point follows
        finished.append(True)

    assert comfort(command) == status
    assert finished, "the command went on to its end"
    stderr = capsys.readouterr().err
    assert "interrupted" in stderr and "Traceback" not in stderr and "Exception ignored" not in stderr
    assert signal.getsignal(signal.SIGTERM) is interrupts.record, "a request from here on only sets the status"
    assert comfort(lambda: None) == 0, "the request was consumed"


SWALLOWING_COMMAND = """
import signal, sys, weakref
import typer
from comfortkit.cli import app as cli
from comfortkit.runtime.writing import write_text_atomic

class Figure:
    pass

def report(out: str):
    figure = Figure()
    weakref.finalize(figure, signal.raise_signal, signal.SIGTERM)
    del figure  # SIGTERM lands in the finaliser, whose exceptions CPython ignores
    typer.echo("the command went on")
    write_text_atomic(out, "a finished run")

cli.app = typer.Typer()
cli.app.command()(report)
cli.main()
"""


def test_a_sigterm_swallowed_in_a_finaliser_stops_the_command_before_its_next_output(tmp_path):
    out = tmp_path / "summary.json"
    result = subprocess.run(
        [sys.executable, "-c", SWALLOWING_COMMAND, str(out)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 143, result.stderr
    assert result.stdout == "the command went on\n"
    assert "interrupted" in result.stderr and "Traceback" not in result.stderr
    assert not list(tmp_path.iterdir()), "neither the output nor its temporary is left"
