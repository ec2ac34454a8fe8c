"""Inverse design: the stiffness ratios (and psi0, k_s) that minimise drag under constraints."""

from .api import DesignResult, design

__all__ = ["DesignResult", "design"]
