"""The quasi-static (squeeze) detection path: a chain's elbow loaded by a squeeze that the transient
thresholds on F^ do not see.

A squeeze acts on both links of chain i and reaches the platform only as a force through the
coupling joint C_i: on the bench's poses 25-45 % of it shows in F^, so eps_r = 10 N waits for a
25-40 N squeeze, and a slow squeeze settles below it (a held hand at the end of a task: 18-24 N,
|F^| < 8 N; docs/design.md, "Contact physics"). The structure tells more: under the hypothesis "F^ comes from chain i"
(``contact.chain``) F^ is explained by two joint torques, and the elbow's is what a squeeze
produces. Every cycle, per chain:

1. (tau_a,i, tau_p,i, residual_i) = ``contact.chain.chain_hypotheses(J_qx, F^)``; the opening
   torque -sgn(sin qp_i) tau_p,i is positive when the wrench pushes the elbow open (a squeeze);
2. both are low-passed (first order, ``time_constant_s``): the quasi-static part, next to the
   transient path's instantaneous test;
3. chain i is *consistent* when its filtered residual (the moment of F^ about C_i) is at most
   ``residual_floor_Nm`` or ``max_distance_m`` x |f^| (the line of action passes within that
   distance of C_i); a platform contact whose line of action misses the coupling joints is
   consistent with no chain;
4. chain i is *loaded* when it is consistent and its filtered opening torque has been at least
   ``elbow_torque_Nm`` = ``squeeze_N`` x ``lever_m`` (the squeeze, in N, that the torque means at
   the stated lever from the elbow) for ``dwell_s``; the threshold is raised while the commanded
   motion accelerates (where the model's error lives; ``accel_gain_Nm``). The dwell leaves fast
   contacts to the transient path: a link-2 collision at speed that pushes the elbow open loads
   it too, and is a collision (docs/clamping.md, "The quasi-static path"). It stays
   loaded until the torque falls below ``release_fraction`` of the threshold (hysteresis), or the
   chain becomes inconsistent.

The loaded chain with the largest opening torque is reported, with how far each elbow has closed
since its squeeze began (the last cycle its torque was below ``onset_fraction`` of the
threshold): an elbow opening that undoes that much releases the object (control.planner).

5. per chain, ``above_floor``: the filtered opening torque has been at least the floor for a robot
   at rest, ``rest_squeeze_N`` x 0.15 m, with the filtered residual at most ``rest_distance_m`` x
   |f^| (no residual floor: a squeeze's line of action passes through C_i), for ``rest_dwell_s``.
   The planner reads it only at rest, where it releases an elbow that settled below the threshold.

One torque, several squeezes: the torque a squeeze gives depends on where along link 2 the object
touches, which the motor torques do not tell (a force on link 2 reaches the platform through C_i
wherever it acts). The elbow opening's stretch (``contact.elbow_opening.LEVERS``, 5-15 cm) bounds
it: the threshold 1.05 Nm is a squeeze of 7.0 N at 15 cm, 10.5 N at 10 cm and 21 N at 5 cm, the
floor 0.15 Nm one of 1.0, 1.5 and 3.0 N (docs/clamping.md). ``squeeze_N`` reads the loaded torque
at ``lever_m``.

The defaults sit between what a free motion and a squeezed hand give (measured on the twin:
docs/clamping.md, "The quasi-static path"). A platform contact whose line of action passes close
to a coupling joint is consistent with that chain: the physics' own ambiguity (d_i = 0), and the
dwell leaves such contacts, which are fast, to the transient path.
"""

from __future__ import annotations

from .settings import QuasiStaticSettings

__all__ = ["QuasiStaticSettings"]  # declared in control.settings; the path runs in the core (squeeze.hpp)
