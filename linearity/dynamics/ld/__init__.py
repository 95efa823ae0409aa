"""Native Lipkin-Duffy (LD) derivation of the closed-form equations of motion (report ch. 2).

Modules, in the order data flows:

* :mod:`~linearity.dynamics.ld.dh` — modified-DH tables; URDF/Pinocchio → DH conversion, inertial
  parameters moved from the joint frames into the DH frames ``B_j``; DH table files.
* :mod:`~linearity.dynamics.ld.terms` — LD terms P…Z (single/multi index, increasing/decreasing,
  eq. E.1–E.8), duals (E.9), as plain functions.
* :mod:`~linearity.dynamics.ld.chain` — every kinematic/inertial quantity as a symengine number or symbol.
* :mod:`~linearity.dynamics.ld.derivatives` — LD symbols, their expansions and the derivative rules
  ``∂[M]/∂θ_i = [M_c…i][dθ][M_j…n]`` (eq. 2.23–2.34).
* :mod:`~linearity.dynamics.ld.lagrange` — energies in LD form, Lagrange's equations → H, C, G.
* :mod:`~linearity.dynamics.ld.springs_ld` — spring energy (eq. 2.12–2.15).
* :mod:`~linearity.dynamics.ld.grouping` — Gautier-Khalil grouping (eq. 2.18–2.19).
* :mod:`~linearity.dynamics.ld.printing`, :mod:`~linearity.dynamics.ld.api` — text (report listing), LaTeX,
  Python and C output; ``robot_equations``.
* :mod:`~linearity.dynamics.ld.to_casadi`, :mod:`~linearity.dynamics.ld.engine` — CasADi functions;
  ``LDDynamics`` behind ``build_dynamics(robot, engine="ld")``.
* :mod:`~linearity.dynamics.ld.index_symbolic` — the Linearity Index with symbolic kinematics and
  kinematic design with IPOPT.
"""
