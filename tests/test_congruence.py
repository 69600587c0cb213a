"""Congruent-element batching reproduces the element-by-element matrices."""

import numpy as np
from railvti.fem.congruence import unique_elements
from railvti.fem.elements.hex8 import Hex8Formulation, hex8_stiffness
from railvti.fem.materials import isotropic_D


def test_translated_copies_share_one_matrix_and_others_do_not():
    rng = np.random.default_rng(5)
    cube = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    distorted = cube + 0.1 * rng.standard_normal(cube.shape)
    shapes = [cube, distorted, cube * [2.0, 1.0, 1.0]]
    X, mat = [], []
    for k in range(30):
        s = k % 3
        X.append(shapes[s] + rng.uniform(-50, 50, 3))  # translated copies
        mat.append(k % 2)
    X, mat = np.array(X), np.array(mat)
    rep, inv = unique_elements(X, mat)
    assert rep.size == 6  # 3 shapes x 2 materials
    D = np.stack([isotropic_D(1e9, 0.3), isotropic_D(3e9, 0.2)])
    K_all = hex8_stiffness(X, D[mat], Hex8Formulation.INCOMPATIBLE)
    K_rep = hex8_stiffness(X[rep], D[mat[rep]], Hex8Formulation.INCOMPATIBLE)
    # translation invariance of the element matrices: round-off only
    np.testing.assert_allclose(K_rep[inv], K_all, rtol=0, atol=1e-12 * np.abs(K_all).max())
