"""The control loop's arithmetic, compiled with numba: the grasp geometry and
eqs. 25-26 (`kernels`), the named tuples they pass (`data`), small dense
linear algebra (`smallmat`), eq. 11's object-contact map (`contact_map`),
the squeeze QP (`qp`), planar M, C v, tau_g (`planar_dynamics`), and the
numpy references that define them (`reference`).

May import `analysis`, `plant` and `scenario`."""
