"""The second-order theory: the loads in equilibrium on the deflected geometry.

By fixed-point iteration from the linear answer. Each iteration resolves gravity and the
external loads in the bent links' joint frames, runs RNEA on the deflected chain (each
child's wrench through its displaced lever arm, and the displaced weight of every
flexible link and what rides on it as an extra moment at its joint), and adds to each
cantilever the moment ∫ₓᴸ u′(ξ) × V(ξ) dξ that its outboard loads V gain from the
deflection u — the beam-column effect, by which a compressed raised link bends more — as
couples at Gauss nodes along the span. A converged equilibrium is then probed for
buckling with a sideways disturbance (:meth:`SecondOrder._probe`): the loads alone excite
no instability where they have no lateral component.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from boomkit.errors import BoomkitError
from boomkit.kinematics import cross3
from boomkit.statics import LinkLoads, beam_loads, external_wrenches, line_load, outboard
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
#: The sideways disturbance of the buckling probe: every link's tip by this fraction of
#: its span (small enough to stay linear, far above the tolerance).
_PROBE = 1e-4
#: The critical total weight of a uniform cantilever column is this many EI/L².
_SELF_WEIGHT_CRITICAL = 7.837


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
            drives=engine.drives(wrench, first.liMi, chain, responses),
        )

    def _iterate(
        self, engine: Engine, first: Evaluation, skip: np.ndarray
    ) -> tuple[Sequence[LinkLoads], Sequence[Response], Chain, np.ndarray, np.ndarray, np.ndarray]:
        """The iteration: loads, responses, chain, static torques, wrenches, iterations.

        Raises:
            BoomkitError: a pose does not converge, or converges to an equilibrium past
                buckling (:meth:`_probe`).
        """
        loads, responses, chain = first.loads, first.responses, first.chain
        n = first.q.shape[0]
        iterations = np.zeros(n, dtype=int)
        previous = self._watch(engine, responses, chain)
        change = np.full(n, np.inf)
        ratio = np.zeros(n)
        growing = np.zeros(n, dtype=int)
        for iteration in range(1, SECOND_ORDER_ITERATIONS + 1):
            loads, responses, chain, static, wrench = self._step(
                engine, first, loads, responses, chain
            )
            now = self._watch(engine, responses, chain)
            step = np.abs(now - previous).max(axis=1)
            previous = now
            growing = np.where(step > change, growing + 1, 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(np.isfinite(change) & (change > 0), step / change, 0.0)
            # Poses already refused as implausible are carried along, not waited for.
            change = np.where(skip, 0.0, step)
            growing[skip] = 0
            moving = change >= SECOND_ORDER_TOL
            iterations[~moving & (iterations == 0)] = iteration
            if not moving.any():
                if first.check_buckling:
                    self._probe(engine, first, skip, loads, responses, chain)
                return loads, responses, chain, static, wrench, iterations
            if np.any(growing >= 3) or not np.all(np.isfinite(change)):
                break
        bad = int(np.flatnonzero(change >= SECOND_ORDER_TOL)[0])
        if growing[bad] >= 3 and np.isfinite(ratio[bad]):
            raise BoomkitError(self._buckled(engine, loads, bad, ratio[bad]))
        raise BoomkitError(
            f"second-order statics do not converge at pose {bad} (the endpoint still moves "
            f"{change[bad]:.3g} m per iteration after {iteration}): the boom is too soft for "
            "its loads, or near buckling; check the EI values and the loads, or use "
            "--theory linear"
        )

    def _step(
        self,
        engine: Engine,
        first: Evaluation,
        loads: Sequence[LinkLoads],
        responses: Sequence[Response],
        chain: Chain,
    ) -> tuple[list[LinkLoads], list[Response], Chain, np.ndarray, np.ndarray]:
        """One iteration: the loads on the geometry of ``chain``, and their response.

        Returns:
            The loads, responses and chain, the static torques and the joint wrenches.
        """
        q, liMi, spans = first.q, first.liMi, first.spans
        key, points = first.key, first.points
        n = q.shape[0]
        case = engine.case
        transforms, oD, _, _ = chain
        # Each joint on the section it rides on, turned where its drive gives.
        bent = engine.bent_placements(chain, liMi)
        # The displaced weight (and wind, tip force) of what rides on each link,
        # as a moment at its joint; the children's displacement is in `bent`.
        extra = np.zeros((n, engine.nj, 6))
        for k, (t, ld, r) in enumerate(zip(engine.tables, loads, responses, strict=True)):
            nc, nf, ns, ng, npt = engine.counts(k, key, points[k])
            g0 = nc + nf + ns
            L = spans[:, k]
            u_g = r.disp[:, g0 : g0 + ng]
            q_g = line_load(ld, L[:, None] * _GAUSS_F)
            weight = (_GAUSS_W * L[:, None])[..., None]
            moment = (weight * cross3(u_g, q_g)).sum(1)
            if npt:
                u_p = r.disp[:, g0 + ng : g0 + ng + npt]
                moment = moment + cross3(u_p, ld.forces[:, nc : points[k]]).sum(1)
            extra[:, t.link.joint_id, 3:] = moment @ t.link.jRb.T
        fext = external_wrenches(case, oD)
        fext = extra if fext is None else fext + extra
        _, static, wrench = engine.vector.statics(q, bent, oD, fext)
        # The cylinders between their attachments on the bent links.
        drives = engine.drives(wrench, liMi, chain, responses)
        # Child wrenches turned by the bent sections, applied at their span points.
        mixed = bent.copy()
        mixed[..., :3, 3] = liMi[..., :3, 3]
        base = beam_loads(case, mixed, oD, wrench, spans, drives)
        new_loads = [
            self.with_couples(ld, spans[:, k], self._couples(engine, k, ld, r, spans[:, k], key))
            for k, (ld, r) in enumerate(zip(base, responses, strict=True))
        ]
        new_responses = engine.responses(new_loads, points, spans, liMi, key, None)
        new_chain = engine.compose(new_responses, liMi, first.oMi, first.all_frames, drives)
        return new_loads, new_responses, new_chain, static, wrench

    def _probe(
        self,
        engine: Engine,
        first: Evaluation,
        skip: np.ndarray,
        loads: Sequence[LinkLoads],
        responses: Sequence[Response],
        chain: Chain,
    ) -> None:
        """Refuse an equilibrium past buckling, whatever the loads excite.

        The iteration only sees the instability its loads excite: a column exactly
        vertical, or any boom sideways out of the plane its loads act in, has no lateral
        load, and its unstable straight equilibrium converges at once. So every converged
        pose with a link in compression is disturbed sideways in both bending directions
        (a lateral load bending every tip by :data:`_PROBE` of its span), and the
        disturbance followed for two iterations: it shrinks by the factor ρ per iteration
        (the compression over the critical load, for the mode it excites most) while
        the equilibrium is stable, and grows when ρ ≥ 1.

        Raises:
            BoomkitError: a pose past buckling (ρ ≥ 1).
        """
        compressed = (self._compression(engine, loads) > 0.0).any(axis=1) & ~skip
        if not compressed.any():
            return
        spans = first.spans
        seeded = []
        for k, (t, ld) in enumerate(zip(engine.tables, loads, strict=True)):
            L = spans[:, k]
            # The uniform load q that bends a cantilever's tip by δ is 8 EI δ / L⁴.
            scale = 8.0 * _PROBE / L**3
            lateral = np.stack(
                [np.zeros_like(L), scale * t.stiffness.EI, scale * t.stiffness.EI_lateral], axis=1
            )
            lateral[~compressed] = 0.0
            seeded.append(replace(ld, q_root=ld.q_root + lateral, q_tip=ld.q_tip + lateral))
        start = self._watch(engine, responses, chain)
        s_responses = engine.responses(seeded, first.points, spans, first.liMi, first.key, None)
        s_chain = engine.compose(s_responses, first.liMi, first.oMi, first.all_frames, first.drives)
        s_loads: Sequence[LinkLoads] = loads
        sizes = []
        for _ in range(2):
            s_loads, s_responses, s_chain, _, _ = self._step(
                engine, first, s_loads, s_responses, s_chain
            )
            sizes.append(np.abs(self._watch(engine, s_responses, s_chain) - start).max(axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = np.where(compressed, sizes[1] / sizes[0], 0.0)
        rho = np.where(np.isfinite(rho), rho, np.inf)
        past = np.flatnonzero(compressed & (rho >= 1.0))
        if past.size:
            raise BoomkitError(self._buckled(engine, loads, int(past[0]), float(rho[past[0]])))

    @staticmethod
    def _compression(engine: Engine, loads: Sequence[LinkLoads]) -> np.ndarray:
        """Each link's compression over its own Euler load, (n, links).

        The link as a cantilever clamped at its joint, by Dunkerley's sum (a lower bound
        of the critical load, within a few per cent): every point force pushing towards
        the root at a from it over π²EI/4a², plus the axial self-weight over 7.84 EI/L²
        (the critical total weight of a uniform cantilever), EI the smaller of its two.
        """
        out = []
        for t, ld in zip(engine.tables, loads, strict=True):
            EI = min(t.stiffness.EI, t.stiffness.EI_lateral)
            L = ld.length
            push = np.maximum(-ld.forces[..., 0], 0.0)
            a = ld.positions
            point = (push * 4.0 * a * a).sum(axis=1) / (np.pi**2 * EI)
            line = outboard(ld, np.zeros((L.shape[0], 1)), points=False)[:, 0]
            weight = np.maximum(-line[:, 0], 0.0)
            out.append(point + weight * L * L / (_SELF_WEIGHT_CRITICAL * EI))
        return np.stack(out, axis=1)

    def _buckled(self, engine: Engine, loads: Sequence[LinkLoads], pose: int, rho: float) -> str:
        """The one-line refusal of pose ``pose``, past buckling by the factor ``rho``."""
        ratios = self._compression(engine, loads)[pose]
        k = int(np.argmax(ratios))
        return (
            f"pose {pose} is past buckling: in second-order statics a small sideways "
            f"disturbance grows {rho:.3g}-fold per iteration (≥ 1: the compression exceeds "
            f"the boom's critical load; the most compressed link, "
            f"'{engine.tables[k].link.name}', carries {ratios[k]:.3g} times the Euler load it "
            "would have clamped at its joint); lighten the loads or stiffen the "
            "links (--theory linear ignores buckling)"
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
        weight = (_GAUSS_W * L[:, None])[..., None]
        return weight * cross3(slope, outboard(loads, xi))

    def _watch(self, engine: Engine, responses: Sequence[Response], chain: Chain) -> np.ndarray:
        """What convergence is judged on: every link's tip and the endpoint, (n, 3 (l + 1))."""
        frames = chain[3]
        end = frames[:, 0] if frames.shape[1] == 1 else frames[:, engine.frame_id]
        return np.concatenate([*(r.disp[:, -1] for r in responses), end[:, :3, 3]], axis=1)
