"""Finite-element building blocks: reference elements, quadrature, vectorised assembly."""
