"""Verification of matings (Burdea & Wolfson, Fig. 1): the verifier protocol."""

from .protocol import Mating, Verdict, Verifier

__all__ = ["Mating", "Verdict", "Verifier"]
