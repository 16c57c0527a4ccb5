"""The one error tree of the project: every error we raise on purpose is a MecoError; a failed task carries one
ErrorCode."""

from enum import StrEnum


class MecoError(Exception):
    """Root of all errors raised by the twin and the engine."""


class UnknownName(MecoError, KeyError):
    """A name (family, robot, object, agent) that does not exist; the message lists the valid ones."""

    def __init__(self, kind: str, name: str, valid: list[str] | tuple[str, ...]) -> None:
        super().__init__(f"unknown {kind} {name!r}; valid: {', '.join(sorted(valid))}")
        self.kind, self.name, self.valid = kind, name, tuple(valid)

    def __str__(self) -> str:
        return self.args[0]


class ErrorCode(StrEnum):
    """Why a task failed, as a client branches on it (in the spirit of MoveIt's MoveItErrorCodes); the message
    beside it says the particulars."""

    PLANNING_FAILED = "PLANNING_FAILED"
    INVALID_REQUEST = "INVALID_REQUEST"
    START_STATE_IN_COLLISION = "START_STATE_IN_COLLISION"
    TIMED_OUT = "TIMED_OUT"
    NO_IK_SOLUTION = "NO_IK_SOLUTION"
    INVALID_MOTION_PLAN = "INVALID_MOTION_PLAN"
    LLM_UNAVAILABLE = "LLM_UNAVAILABLE"
    WORKER_LOST = "WORKER_LOST"
    INTERNAL_ERROR = "INTERNAL_ERROR"


# What each code means, as the OpenAPI schema documents it.
CODE_MEANINGS: dict[ErrorCode, str] = {
    ErrorCode.PLANNING_FAILED: "the planners (S-Planner, then the LLM) ended without completing the task",
    ErrorCode.INVALID_REQUEST: "the scene or the request cannot be planned as given (e.g. refused scene)",
    ErrorCode.START_STATE_IN_COLLISION: "a robot's given start state touches something",
    ErrorCode.TIMED_OUT: "allowed_planning_time passed before the plan was ready",
    ErrorCode.NO_IK_SOLUTION: "planning ended on a goal no robot configuration reaches",
    ErrorCode.INVALID_MOTION_PLAN: "a plan failed its validation as it would be served",
    ErrorCode.LLM_UNAVAILABLE: "the LLM endpoint failed or answered nothing usable",
    ErrorCode.WORKER_LOST: "every attempt lost its worker (a crash or the job time limit)",
    ErrorCode.INTERNAL_ERROR: "a fault of ours: the worker's log has the traceback",
}


class CodedError(MecoError):
    """An error a job reports with its own code (a timed-out task, a start state in collision)."""

    code: ErrorCode = ErrorCode.INTERNAL_ERROR

    def __init__(self, message: str, code: ErrorCode | None = None) -> None:
        super().__init__(message)
        if code is not None:
            self.code = code


class TimedOut(CodedError):
    """The task's allowed planning time has passed: whatever stage it is in stops."""

    code = ErrorCode.TIMED_OUT
