"""The physics every layer above builds on: the arm's parameters (:mod:`~flexarm.physics.params`) and the
one physics source (:mod:`~flexarm.physics._generated`, written by tools/generate_derivatives.py): the
accelerations, inverse dynamics, the forces on either joint, Coulomb friction, motor inertia and every
derivative, as compiled scalar functions. The kernels and the model both read it; it reads neither."""
