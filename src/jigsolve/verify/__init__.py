"""Verification of matings and the feedback loop (Burdea & Wolfson, Fig. 1).

The robot's verifier lives in :mod:`jigsolve.robot.verifier`: robot uses verify, never the reverse.
"""

from .loop import LoopConfig, LoopResult, LoopRound, solution_matings, verification_loop
from .protocol import Mating, Verdict, Verifier
from .verifiers import AskVerifier, OracleVerifier, draw_mating, oracle_from_truth

__all__ = ["AskVerifier", "LoopConfig", "LoopResult", "LoopRound", "Mating", "OracleVerifier", "Verdict",
           "Verifier", "draw_mating", "oracle_from_truth", "solution_matings", "verification_loop"]
