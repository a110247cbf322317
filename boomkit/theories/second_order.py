"""The second-order theory: the loads in equilibrium on the deflected geometry.

By fixed-point iteration from the linear answer. Each iteration resolves gravity and the
external loads in the bent links' joint frames, runs RNEA on the deflected chain (each
child's wrench through its displaced lever arm, and the displaced weight of every
flexible link and what rides on it as an extra moment at its joint), and adds to each
cantilever the moment ∫ₓᴸ u′(ξ) × V(ξ) dξ that its outboard loads V gain from the
deflection u — the beam-column effect, by which a compressed raised link bends more — as
couples at Gauss nodes along the span.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from boomkit.errors import BoomkitError
from boomkit.kinematics import cross3
from boomkit.statics import LinkLoads, beam_loads, external_wrenches
from boomkit.theories.base import Chain, Evaluation, Response, Theory, register_theory

if TYPE_CHECKING:
    from collections.abc import Sequence

    from boomkit.deflection import Engine

__all__ = ["SECOND_ORDER_ITERATIONS", "SECOND_ORDER_TOL", "SecondOrder"]

#: Gauss–Legendre nodes and weights on [0, 1]: where second-order statics integrates
#: along each span.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_GAUSS_F, _GAUSS_W = (_NODES + 1.0) / 2.0, _WEIGHTS / 2.0
#: The slope between the Gauss nodes: the polynomial of degree 7 through them, whose
#: coefficients (in powers of the span fraction) this matrix gives.
_GAUSS_FIT = np.linalg.inv(np.vander(_GAUSS_F, _GAUSS_F.size, increasing=True))
_POWERS = np.add.outer(np.arange(_GAUSS_F.size), np.arange(_GAUSS_F.size)).reshape(-1) + 1
#: Second-order iteration: stop when no link's tip and no endpoint moves by more than
#: this between two iterations [m] (each iteration shrinks the change 20- to 100-fold,
#: so what is left is a few nanometres) …
SECOND_ORDER_TOL = 1e-7
#: … within this many iterations, or refuse the pose.
SECOND_ORDER_ITERATIONS = 40


@register_theory
class SecondOrder(Theory):
    """Equilibrium on the bent boom (module docstring).

    Sections at the Gauss nodes (the slopes the couples and the shortening need) and at
    every point load (their displaced lever arms), couples at the Gauss nodes.
    """

    name = "second-order"
    nodes = _GAUSS_F
    load_sites = True

    def __init__(self) -> None:
        #: Per (link, sensor fractions): the map from the node slopes of a fixed-geometry
        #: link to the slopes at its wanted sections' nodes, and the quadrature weights.
        self._shortening_basis: dict[
            tuple[int, tuple[float, ...]], tuple[np.ndarray, np.ndarray]
        ] = {}

    def shortening(
        self,
        engine: Engine,
        k: int,
        key: tuple[float, ...],
        x: np.ndarray,
        L: np.ndarray,
        rot: np.ndarray,
        fixed: bool,
    ) -> np.ndarray:
        """How far sections move back along the span as the link bends [m], (n, s).

        An inextensible centreline that bends with slopes v′, w′ brings the section at x
        closer to the root by ½ ∫₀ˣ (v′² + w′²) dξ (second order in the slopes). The slope
        is the degree-7 polynomial through its values at the Gauss nodes, so the
        integral is exact for the polynomial slopes of distributed and end loads. Only
        the sections that carry something (children, frames) and the tip move; the
        others' shortening changes no lever arm by more than a few parts in 10⁵ of the
        second-order correction and is left out.
        """
        nc, nf, ns, ng, _ = engine.counts(k, key, 0)
        g0 = nc + nf + ns
        nodes = rot[:, g0 : g0 + ng]
        slopes = np.concatenate([nodes[..., 2], -nodes[..., 1]], axis=0)  # (2n, 8)
        n = x.shape[0]
        wanted = [*range(nc + nf), x.shape[1] - 1]
        out = np.zeros(x.shape)
        if fixed:
            # Gauss quadrature on [0, f] of each wanted section, through a constant map
            # from the slopes at the span's nodes to the slopes at that section's nodes.
            cached = self._shortening_basis.get((k, key))
            if cached is None:
                f = x[0, wanted] / L[0]
                mapped = (f[:, None] * _GAUSS_F).reshape(-1)
                values = np.vander(mapped, _GAUSS_F.size, increasing=True) @ _GAUSS_FIT
                # Each section's quadrature weights in a block column: a matrix product sums.
                weights = np.zeros((mapped.size, f.size))
                for i in range(f.size):
                    weights[i * _GAUSS_F.size : (i + 1) * _GAUSS_F.size, i] = f[i] * _GAUSS_W
                cached = self._shortening_basis[(k, key)] = (values.T.copy(), weights)
            values_t, weights = cached
            at = slopes @ values_t  # the slopes at every wanted section's nodes, (2n, s × 8)
            squared = (at * at) @ weights
            out[:, wanted] = 0.5 * L[:, None] * (squared[:n] + squared[n:])
            return out
        coef = slopes @ _GAUSS_FIT.T  # powers of the span fraction
        products = coef[:n, :, None] * coef[:n, None, :] + coef[n:, :, None] * coef[n:, None, :]
        f = x[:, wanted] / L[:, None]
        basis = f[..., None] ** _POWERS / _POWERS
        out[:, wanted] = 0.5 * L[:, None] * np.einsum("nsm,nm->ns", basis, products.reshape(n, -1))
        return out

    def solve(self, engine: Engine, first: Evaluation, skip_implausible: bool) -> Evaluation:
        """Fixed-point iteration of the loads on the deflected geometry (module docstring).

        Poses whose linear answer is implausible are, with ``skip_implausible``, carried
        along without being waited for and flagged as refused.

        Raises:
            BoomkitError: the iteration does not converge.
        """
        n = first.q.shape[0]
        skip = np.zeros(n, dtype=bool)
        if skip_implausible:
            skip = engine.batch_state(first).implausible()
        loads, responses, chain, static, wrench, iterations = self._iterate(engine, first, skip)
        return replace(
            first,
            loads=loads,
            responses=responses,
            chain=chain,
            static=static,
            wrench=wrench,
            iterations=iterations,
            refused=skip,
        )

    def _iterate(
        self, engine: Engine, first: Evaluation, skip: np.ndarray
    ) -> tuple[Sequence[LinkLoads], Sequence[Response], Chain, np.ndarray, np.ndarray, np.ndarray]:
        """The iteration: loads, responses, chain, static torques, wrenches, iterations."""
        q, liMi, oMi, spans = first.q, first.liMi, first.oMi, first.spans
        key, points, all_frames = first.key, first.points, first.all_frames
        loads, responses, chain = first.loads, first.responses, first.chain
        n = q.shape[0]
        case = engine.case
        iterations = np.zeros(n, dtype=int)
        previous = self._watch(engine, responses, chain)
        change = np.full(n, np.inf)
        growing = np.zeros(n, dtype=int)
        for iteration in range(1, SECOND_ORDER_ITERATIONS + 1):
            transforms, oD, _, _ = chain
            bent = liMi.copy()
            for i, at in engine.joint_site.items():
                bent[:, i] = transforms[at] @ liMi[:, i]
            # The displaced weight (and wind, tip force) of what rides on each link,
            # as a moment at its joint; the children's displacement is in `bent`.
            extra = np.zeros((n, engine.nj, 6))
            for k, (t, ld, r) in enumerate(zip(engine.tables, loads, responses, strict=True)):
                nc, nf, ns, ng, npt = engine.counts(k, key, points[k])
                g0 = nc + nf + ns
                L = spans[:, k]
                u_g = r.disp[:, g0 : g0 + ng]
                q_g = ld.q_root[:, None] + (ld.q_tip - ld.q_root)[:, None] * _GAUSS_F[:, None]
                weight = (_GAUSS_W * L[:, None])[..., None]
                moment = (weight * cross3(u_g, q_g)).sum(1)
                if npt:
                    u_p = r.disp[:, g0 + ng : g0 + ng + npt]
                    moment = moment + cross3(u_p, ld.forces[:, nc : points[k]]).sum(1)
                extra[:, t.link.joint_id, 3:] = moment @ t.link.jRb.T
            fext = external_wrenches(case, oD)
            fext = extra if fext is None else fext + extra
            _, static, wrench = engine.vector.statics(q, bent, oD, fext)
            # Child wrenches turned by the bent sections, applied at their span points.
            mixed = bent.copy()
            mixed[..., :3, 3] = liMi[..., :3, 3]
            base = beam_loads(case, mixed, oD, wrench, spans)
            loads = [
                self.with_couples(
                    ld, spans[:, k], self._couples(engine, k, ld, r, spans[:, k], key)
                )
                for k, (ld, r) in enumerate(zip(base, responses, strict=True))
            ]
            responses = engine.responses(loads, points, spans, liMi, key, None)
            chain = engine.compose(responses, liMi, oMi, all_frames)
            now = self._watch(engine, responses, chain)
            step = np.abs(now - previous).max(axis=1)
            previous = now
            growing = np.where(step > change, growing + 1, 0)
            # Poses already refused as implausible are carried along, not waited for.
            change = np.where(skip, 0.0, step)
            growing[skip] = 0
            moving = change >= SECOND_ORDER_TOL
            iterations[~moving & (iterations == 0)] = iteration
            if not moving.any():
                return loads, responses, chain, static, wrench, iterations
            if np.any(growing >= 3) or not np.all(np.isfinite(change)):
                break
        bad = int(np.flatnonzero(change >= SECOND_ORDER_TOL)[0])
        raise BoomkitError(
            f"second-order statics do not converge at pose {bad} (the endpoint still moves "
            f"{change[bad]:.3g} m per iteration after {iteration}): the boom is too soft for "
            "its loads, or near buckling; check the EI values and the loads, or use "
            "--theory linear"
        )

    def _couples(
        self,
        engine: Engine,
        k: int,
        loads: LinkLoads,
        response: Response,
        L: np.ndarray,
        key: tuple[float, ...],
    ) -> np.ndarray:
        """Beam-column couples at the Gauss nodes: w L u′(ξ) × V(ξ), beam frame, (n, nodes, 3).

        V(ξ) is the resultant of the loads outboard of ξ: the point forces beyond it and
        the distributed load from ξ to L; u′ = (0, v′, w′) the slope of the deflection.
        """
        nc, nf, ns, ng, _ = engine.counts(k, key, loads.positions.shape[1])
        g0 = nc + nf + ns
        xi = L[:, None] * _GAUSS_F  # (n, nodes)
        rot = response.rot[:, g0 : g0 + ng]
        slope = np.stack([np.zeros_like(xi), rot[..., 2], -rot[..., 1]], axis=-1)
        beyond = (loads.positions[:, None, :] > xi[..., None]).astype(float)
        outboard = np.einsum("ngk,nki->ngi", beyond, loads.forces)
        Lc = L[:, None, None]
        x3 = xi[..., None]
        dq = loads.q_tip - loads.q_root
        outboard = outboard + loads.q_root[:, None] * (Lc - x3)
        outboard = outboard + dq[:, None] * (Lc * Lc - x3 * x3) / (2.0 * Lc)
        weight = (_GAUSS_W * L[:, None])[..., None]
        return weight * cross3(slope, outboard)

    def _watch(self, engine: Engine, responses: Sequence[Response], chain: Chain) -> np.ndarray:
        """What convergence is judged on: every link's tip and the endpoint, (n, 3 (l + 1))."""
        frames = chain[3]
        end = frames[:, 0] if frames.shape[1] == 1 else frames[:, engine.frame_id]
        return np.concatenate([*(r.disp[:, -1] for r in responses), end[:, :3, 3]], axis=1)
