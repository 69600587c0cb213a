"""Structured hexahedral meshes for the element and half-space tests."""

import numpy as np


def box_from_axes(xs, ys, zs):
    """Structured hex8 mesh on tensor coordinates; nodes (N, 3), conn (E, 8) VTK order."""
    Z, Y, X = np.meshgrid(zs, ys, xs, indexing="ij")
    nodes = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    nx, ny, nz = len(xs) - 1, len(ys) - 1, len(zs) - 1

    def nid(i, j, k):
        return (k * (ny + 1) + j) * (nx + 1) + i

    k, j, i = (
        a.ravel() for a in np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    )
    conn = np.stack(
        [
            nid(i, j, k),
            nid(i + 1, j, k),
            nid(i + 1, j + 1, k),
            nid(i, j + 1, k),
            nid(i, j, k + 1),
            nid(i + 1, j, k + 1),
            nid(i + 1, j + 1, k + 1),
            nid(i, j + 1, k + 1),
        ],
        axis=1,
    )
    return nodes, conn


def box_mesh(nx, ny, nz, lx, ly, lz):
    """Structured brick mesh of [0,lx]x[0,ly]x[0,lz]; nodes (N,3), conn (E,8) VTK order."""
    return box_from_axes(
        np.linspace(0, lx, nx + 1), np.linspace(0, ly, ny + 1), np.linspace(0, lz, nz + 1)
    )
