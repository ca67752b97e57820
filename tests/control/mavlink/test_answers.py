"""A command answered on MAVSDK's callback thread ends its future on the loop, and the plugin's
wrappers are let go once answered (not before, and never one still waiting)."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable
from typing import Any

import pytest

from swarmctl.control.mavlink.answers import RELEASE_AFTER_WALL_S, Answers


class Refused(Exception):
    def __init__(self, result: str, name: str):
        super().__init__(f"{name}: {result}")
        self.result, self.name = result, name


class FakePlugin:
    """As MAVSDK's Python plugin: `*_async` keeps a wrapper of the callback in `_callbacks` and the
    C library calls it later from its own thread."""

    def __init__(self) -> None:
        self._callbacks: list[Any] = []
        self.pending: list[Callable[[str], None]] = []

    def goto_async(self, callback: Callable[[Any, Any], None]) -> None:
        def wrapper(result: str) -> None:
            callback(result, None)

        self._callbacks.append(wrapper)
        self.pending.append(wrapper)

    def answer(self, result: str) -> None:
        """The oldest command's answer, from another thread (MAVSDK's callback thread)."""
        wrapper = self.pending.pop(0)
        t = threading.Thread(target=wrapper, args=(result,))
        t.start()
        t.join()


class Wall:
    def __init__(self) -> None:
        self.s = 0.0

    def __call__(self) -> float:
        return self.s


def _answers(plugin: FakePlugin, wall: Wall) -> Answers:
    return Answers(plugin._callbacks, lambda r: r == "success", Refused, wall_s=wall)


async def test_a_success_answered_on_another_thread_ends_the_future() -> None:
    plugin, wall = FakePlugin(), Wall()
    answers = _answers(plugin, wall)
    done = answers.send("goto_location", plugin.goto_async)
    await asyncio.sleep(0.01)
    assert not done.done()  # nothing waits in a thread: only the answer ends it
    plugin.answer("success")
    assert await asyncio.wait_for(done, 1.0) is None


async def test_a_refusal_raises_the_failure_built_from_its_result() -> None:
    plugin, wall = FakePlugin(), Wall()
    done = _answers(plugin, wall).send("goto_location", plugin.goto_async)
    plugin.answer("command_denied")
    with pytest.raises(Refused) as exc:
        await asyncio.wait_for(done, 1.0)
    assert exc.value.result == "command_denied" and exc.value.name == "goto_location"


async def test_wrappers_are_released_a_while_after_their_answer_and_kept_while_unanswered() -> None:
    plugin, wall = FakePlugin(), Wall()
    answers = _answers(plugin, wall)
    first = answers.send("goto_location", plugin.goto_async)
    second = answers.send("goto_location", plugin.goto_async)
    assert answers.held == 2
    plugin.answer("success")
    await asyncio.wait_for(first, 1.0)
    answers.release()
    assert answers.held == 2  # just answered: its thread may still be returning through it
    wall.s = RELEASE_AFTER_WALL_S
    answers.release()
    assert answers.held == 1 and plugin._callbacks == plugin.pending  # the unanswered one stays
    wall.s = 10 * RELEASE_AFTER_WALL_S
    answers.release()
    assert answers.held == 1 and not second.done()


async def test_an_answer_after_the_wait_was_given_up_changes_nothing_and_is_released() -> None:
    plugin, wall = FakePlugin(), Wall()
    answers = _answers(plugin, wall)
    done = answers.send("goto_location", plugin.goto_async)
    with pytest.raises(TimeoutError):
        await asyncio.wait_for(done, 0.01)  # as the link's command timeout gives up
    assert done.cancelled()
    plugin.answer("success")
    await asyncio.sleep(0.01)  # the late answer reaches the loop without an error
    wall.s = RELEASE_AFTER_WALL_S
    answers.send("goto_location", plugin.goto_async)  # a new command releases the old wrapper
    assert answers.held == 1


async def test_without_the_plugins_list_nothing_is_released_and_answers_still_arrive() -> None:
    plugin, wall = FakePlugin(), Wall()
    answers = Answers(None, lambda r: r == "success", Refused, wall_s=wall)
    done = answers.send("goto_location", plugin.goto_async)
    plugin.answer("success")
    assert await asyncio.wait_for(done, 1.0) is None
    assert answers.held == 0
