"""Verification of matings and the feedback loop (Burdea & Wolfson, Fig. 1)."""

from .loop import LoopConfig, LoopResult, LoopRound, solution_matings, verification_loop
from .protocol import Mating, Verdict, Verifier
from .verifiers import OracleVerifier, RobotVerifier

__all__ = ["LoopConfig", "LoopResult", "LoopRound", "Mating", "OracleVerifier", "RobotVerifier", "Verdict",
           "Verifier", "solution_matings", "verification_loop"]
