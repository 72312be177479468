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

"""An rclpy node on a context of its own, spun in a background thread.

A program that drives the graph from Python (the demo, a test, a benchmark) keeps its
own code on the main thread and its ROS callbacks on this one; a context of its own
leaves the process's default context and signal handling alone.
"""
import threading

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future

#: the longest single wait of the spin loop; it ends earlier when the node is closed.
_SPIN_SLICE_S = 3600.0


class SpunNode:
    """``node`` (named ``name``) on its own context; :meth:`start` spins it in a daemon
    thread, :meth:`close` stops the thread and releases node and context."""

    def __init__(self, name: str):
        self._context = Context()
        rclpy.init(context=self._context, args=[],
                   signal_handler_options=rclpy.SignalHandlerOptions.NO)
        self.node = Node(name, context=self._context)
        self._executor = EventsExecutor(context=self._context)
        self._stop = Future()
        self._thread = threading.Thread(target=self._spin, daemon=True)

    def start(self) -> None:
        """Start spinning, once every subscription and client of the node is made."""
        self._executor.add_node(self.node)
        self._thread.start()

    def _spin(self):
        try:
            while not self._stop.done() and self._context.ok():
                self._executor.spin_until_future_complete(self._stop, timeout_sec=_SPIN_SLICE_S)
        except ExternalShutdownException:
            pass

    def close(self) -> None:
        """Stop spinning and release the node and the context."""
        if not self._stop.done():
            self._stop.set_result(True)
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self._executor.shutdown(timeout_sec=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
