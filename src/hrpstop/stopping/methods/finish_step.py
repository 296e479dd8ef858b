"""``finish-step``: the naive baseline: complete the planned step, then close the feet."""

from __future__ import annotations

from typing import Any

from hrpstop.stopping.methods import StepChoice, StopMethod, original_step, register_method


@register_method("finish-step")
class FinishStepMethod(StopMethod):
    """Land the step as planned (same length and time); the closing step follows."""

    def choose(
        self, controller: Any, step_index: int, s1_request: float | None = None
    ) -> StepChoice:
        """The original step."""
        s1, ts1 = original_step(controller, step_index)
        return StepChoice(s1, ts1, "finish_step")
