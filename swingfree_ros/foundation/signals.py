# Copyright 2026 swingfree_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Stop signals turned into unwinding, held while children are started or stopped.

A command that owns node processes runs inside :func:`unwind_on_signals`: SIGINT, SIGTERM
and SIGHUP then raise :class:`Interrupted`, so every ``with`` block that owns children
unwinds and stops them instead of the process dying with them running.  A node handles
the same signals itself (``ros.nodes``) and writes its threads' stacks on
``STACK_DUMP_SIGNAL``; the launcher sends that signal before a SIGKILL.
"""
import signal
import threading
from contextlib import contextmanager


#: The signals that stop a command owning node processes (demo, bringup).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: A node that ignored the stop signals gets this before SIGKILL: every node writes every
#: thread's Python stack to its log on it (faulthandler), and the dump is given this long.
STACK_DUMP_SIGNAL = signal.SIGUSR1
STACK_DUMP_WAIT_S = 1.0


class Interrupted(KeyboardInterrupt):
    """A stop signal turned into an exception by :func:`unwind_on_signals`.

    A KeyboardInterrupt, so ``except Exception`` does not swallow it; ``exit_status`` is
    the shell's 128 + signal number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP).
    """

    def __init__(self, signum):
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


class _SignalState:
    """What :func:`unwind_on_signals` has seen: its handler raises only once, and not inside
    an :func:`uninterrupted` section (starting or stopping children), where the signal is
    held until the section ends."""

    active = False
    raised = False
    pending = None
    depth = 0


def _on_stop_signal(signum, frame):
    state = _SignalState
    if state.raised:
        return                      # already unwinding: the stop in progress must finish
    if state.depth:
        state.pending = state.pending or signum
        return
    state.raised = True
    raise Interrupted(signum)


@contextmanager
def unwind_on_signals(signals=STOP_SIGNALS):
    """Within this block, the first of ``signals`` raises :class:`Interrupted` in the main
    thread; later ones are ignored until the block is left, so the unwinding ``with
    ProcessGroup`` blocks always finish stopping their children (by PID).  A no-op
    outside the main thread (signals are delivered only there)."""
    if threading.current_thread() is not threading.main_thread() or _SignalState.active:
        yield
        return
    state = _SignalState
    state.active, state.raised, state.pending, state.depth = True, False, None, 0
    previous = {signum: signal.signal(signum, _on_stop_signal) for signum in signals}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
        state.active = False


@contextmanager
def uninterrupted():
    """Hold a stop signal while children are started or stopped (a child spawned but not
    yet listed would be missed by the stop); raise it when the outermost section ends."""
    state = _SignalState
    state.depth += 1
    try:
        yield
    finally:
        state.depth -= 1
        if not state.depth and state.pending is not None and not state.raised:
            signum, state.pending = state.pending, None
            state.raised = True
            raise Interrupted(signum)
