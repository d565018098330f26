"""Plot helpers: the projected σ ellipses of the PCA figure."""

from __future__ import annotations

import math

import torch

from dlam.eval.plots import projected_ellipses


def test_projected_ellipses_match_an_eigensolver():
    var = torch.rand(5, 6).double() + 0.1
    basis, _ = torch.linalg.qr(torch.randn(6, 2).double())
    major, minor, angle = projected_ellipses(var, basis)
    for i in range(5):
        evals, evecs = torch.linalg.eigh(basis.T @ torch.diag(var[i]) @ basis)
        torch.testing.assert_close(major[i], evals[1].sqrt())
        torch.testing.assert_close(minor[i], evals[0].sqrt())
        direction = torch.tensor(
            [math.cos(math.radians(angle[i])), math.sin(math.radians(angle[i]))]
        )
        assert abs(float(direction.double() @ evecs[:, 1])) > 1 - 1e-6  # parallel to the major axis
