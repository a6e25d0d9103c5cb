"""The 2D fin: the ply stack as a strip in plane strain or plane stress (`model: 2d`).

    system.py     the strip's matrices (P2 plies; P1 water in its pool), supports, frame and bench
                  loads, outputs: its `model.System`
    nonlinear.py  the plies under large displacements and rotations (`fin.deflection: large`): the
                  total Lagrangian internal force and tangent, loads that follow the fin, fin static

Axes: x along the fin from the root, y through the thickness; the span is out of the plane.
Unknowns: the displacement (u_x, u_y) of every P2 node, interleaved (dof 2 k + c).
"""
