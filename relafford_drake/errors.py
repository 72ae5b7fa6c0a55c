"""Named errors a user can cause. The CLI prints one line for each and exits with code 2."""

from __future__ import annotations

import argparse


class RelaffordError(Exception):
    """Base class of every error this package raises on purpose."""


class InstructionError(RelaffordError):
    """The instruction is empty, unmatchable, or not a manipulation request.

    ``candidates`` lists the nearest relations ("microwave: door handle / body") when known.
    """

    def __init__(self, message: str, candidates: tuple[str, ...] = ()):
        if candidates:
            message = f"{message} (nearest: {', '.join(candidates)})"
        super().__init__(message)
        self.candidates = tuple(candidates)


class UnknownObjectError(RelaffordError):
    """An object category, scenario or model path that the station cannot build."""


class ModelLoadError(RelaffordError):
    """A model file (URDF/SDF/mesh) that cannot be read or simulated."""


class KnowledgeBaseError(RelaffordError):
    """The knowledge-base data file is malformed; the message names the entry."""


class ReasonerError(RelaffordError):
    """A reasoner failed (e.g. a dead LLM endpoint) and no fallback was allowed."""


class PerceptionError(RelaffordError):
    """A part could not be segmented or localised in the camera images."""


class UnreachablePoseError(RelaffordError):
    """Inverse kinematics found no joint configuration for a required end-effector pose."""


class TrackingLostError(RelaffordError):
    """The tracker lost the anchor part for longer than allowed."""


class ScenarioError(RelaffordError):
    """A scenario setting (from a file, ``--scenario_text`` or a flag) no episode can run with."""


class PlanningError(RelaffordError):
    """No collision-free path: the start or goal configuration is in collision, or the
    motion planner found no path in its time limit."""


class CommandLineError(RelaffordError):
    """A command-line argument the parser or the run's set-up refuses (not a scenario field)."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but a bad command line raises CommandLineError (one line, exit code 2 in the
    CLI's ``main``) instead of printing the usage block and exiting; ``--help`` is unchanged.
    Here, not in the CLI, so that the bench's own entry points use it without importing the
    CLI (no package below the CLI imports it)."""

    def error(self, message: str):
        raise CommandLineError(f"{message} (see '{self.prog} --help')")


def one_line(error: BaseException) -> str:
    """An error message folded onto one line (Drake's messages can span several)."""
    text = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
    return text or type(error).__name__
