"""The second-order theory: the loads in equilibrium on the deflected geometry.

By Anderson-accelerated fixed-point iteration from the linear answer. Each iteration
resolves gravity and the external loads in the bent links' joint frames, runs RNEA on
the deflected chain (each child's wrench through its displaced lever arm, and the
displaced weight of every flexible link and what rides on it as an extra moment at its
joint), and adds to each cantilever the response to the moment ∫ₓᴸ u′(ξ) × V(ξ) dξ that
its outboard loads V gain from the deflection u — the beam-column effect, by which a
compressed raised link bends more — integrated exactly along the span
(:mod:`boomkit.theories.beam_column`). Plain iteration shrinks the change by the
compression over the critical load per step (0.95 near buckling: hundreds of steps);
Anderson's mixing of the last few iterates (:func:`anderson`) converges in under ten
there (up to 0.99 of the buckling load) and in as few as plain iteration elsewhere.
Each pose is iterated until it has converged, and no further. A converged equilibrium is
then probed for buckling with a sideways disturbance (:meth:`SecondOrder._probe`): the
loads alone excite no instability where they have no lateral component.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from boomkit import _second_order
from boomkit.errors import BoomkitError
from boomkit.sections import TaperedStiffness
from boomkit.statics import (
    DriveForces,
    LinkLoads,
    beam_loads,
    euler_ratios,
    external_wrenches,
)
from boomkit.theories.base import Chain, Evaluation, Response, Theory, register_theory
from boomkit.theories.beam_column import (
    GAUSS_F,
    GAUSS_FIT,
    GAUSS_W,
    TaperedBasis,
    basis,
    kernel_map,
    tapered_basis,
)
from boomkit.theories.iterates import (
    Answer,
    Disturbance,
    Geometry,
    anderson,
    cat_drives,
    cat_loads,
    flatten,
    rigid,
    take,
    take_chain,
    take_drives,
    take_rows,
    unflatten,
)

if TYPE_CHECKING:
    from collections.abc import Sequence

    from boomkit.beam import BeamStiffness
    from boomkit.deflection import Engine

__all__ = ["SECOND_ORDER_ITERATIONS", "SECOND_ORDER_TOL", "SecondOrder"]

_GAUSS_F, _GAUSS_W, _GAUSS_FIT = GAUSS_F, GAUSS_W, GAUSS_FIT
#: Second-order iteration: a pose has converged when what is left of the error of its
#: links' tips and endpoint (about ρ/(1 − ρ) times their last move, ρ the plain
#: iteration's contraction) is below this [m] …
SECOND_ORDER_TOL = 1e-7
#: … within this many iterations, or the pose is refused (Anderson's converges in 2 to 4
#: on the bundled booms, in under 10 up to 0.99 of a column's buckling load).
SECOND_ORDER_ITERATIONS = 60
#: Anderson's memory: the last this many iterates are mixed.
_MEMORY = 3
#: … and their last move below the tolerance over this (the error left is taken as at
#: least this fraction of the last move, whatever ρ: a contraction underestimated from
#: one step cannot accept a move far beyond the tolerance).
_LEAST_LEFT = 0.1
#: The sideways disturbance of the buckling probe: every link's tip by this fraction of
#: its span (small enough to stay linear, far above the tolerance).
_PROBE = 1e-4
#: A disturbance growing by at least this per iteration while its pose still iterates
#: goes on being mapped (its growth judged nearer the answer, where the loads it grows
#: under are the answer's); below it, its second step's growth stands (a few per cent
#: of the loads cannot bring it to 1).
_NEAR = 0.5
#: Up to this many poses and their disturbed states are mapped in one call.
_STACKED = 16
#: Poses per chunk of a moving link's tapered beam-column map (:meth:`SecondOrder._tapered_basis`).
_CHUNK = 64


@register_theory
class SecondOrder(Theory):
    """Equilibrium on the bent boom (module docstring).

    Sections at the Gauss nodes (the slopes the beam-column moment and the shortening
    need) and at every point load (their displaced lever arms). The loads carry zero
    couples at the nodes: the beam-column moment is no point load but a distributed one
    whose response the theory adds (:func:`~boomkit.theories.beam_column.beam_column_response`).
    """

    name = "second-order"
    nodes = _GAUSS_F
    load_sites = True

    def __init__(self) -> None:
        #: Per (link, sensor fractions): the map from the node slopes of a fixed-geometry
        #: link to the slopes at its wanted sections' nodes, and the quadrature weights.
        self._shortening_basis: dict[
            tuple[int, tuple[float, ...], int, bool],
            tuple[int, np.ndarray, np.ndarray, np.ndarray],
        ] = {}
        #: While set, the engine's responses leave the shortening to the theory (which
        #: adds it once the beam-column response is in).
        self._deferred = False
        #: Per sensor fractions, where every link's geometry is fixed: the probe's
        #: disturbance (:meth:`_lateral`), the same in every pose, flat.
        self._lateral_rows: dict[tuple[float, ...], np.ndarray] = {}
        #: Per (link, sensor fractions, point loads) of a fixed-geometry link: what its
        #: beam-column response passes the kernel besides the loads (:meth:`_bend_plan`).
        self._plans: dict[
            tuple[int, tuple[float, ...], int],
            tuple[int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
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
    ) -> np.ndarray | None:
        """How far sections move back along the span as the link bends [m], (n, s).

        An inextensible centreline that bends with slopes v′, w′ brings the section at x
        closer to the root by ½ ∫₀ˣ (v′² + w′²) dξ (second order in the slopes). The slope
        is the degree-7 polynomial through its values at the Gauss nodes, so the
        integral is exact for the polynomial slopes of distributed and end loads. Only
        the sections that carry something (children, frames) and the tip move; the
        others' shortening changes no lever arm by more than a few parts in 10⁵ of the
        second-order correction and is left out. ``None`` while the theory computes the
        responses without it (it adds it after the beam-column response).
        """
        if self._deferred:
            return None
        g0, wanted, values, weights = self._layout(engine, k, key, x, L, fixed)
        out = np.zeros(x.shape)
        _second_order.shortening(rot, g0, L, x, _GAUSS_FIT, wanted, values, weights, out)
        return out

    def _layout(
        self,
        engine: Engine,
        k: int,
        key: tuple[float, ...],
        x: np.ndarray,
        L: np.ndarray,
        fixed: bool,
    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """Where link ``k``'s shortening reads and writes (:meth:`shortening`), cached.

        Its first Gauss node's section, the sections that carry something (children,
        frames) and the tip, and for a fixed-geometry link the constant map from the
        slopes at the span's nodes to the slopes at each wanted section's nodes (Gauss
        quadrature on [0, f] of each) and its quadrature weights f W_j; a moving link's
        slopes are integrated in closed form (empty map).
        """
        cache_key = (k, key, x.shape[1], fixed)
        cached = self._shortening_basis.get(cache_key)
        if cached is not None:
            return cached
        nc, nf, ns, _, _ = engine.counts(k, key, 0)
        wanted = np.array([*range(nc + nf), x.shape[1] - 1], dtype=np.int64)
        values = weights = np.zeros(0)
        if fixed:
            f = x[0, wanted] / L[0]
            mapped = (f[:, None] * _GAUSS_F).reshape(-1)
            values = np.ascontiguousarray(
                (np.vander(mapped, _GAUSS_F.size, increasing=True) @ _GAUSS_FIT).T
            )
            weights = (f[:, None] * _GAUSS_W).reshape(-1)
        cached = self._shortening_basis[cache_key] = (nc + nf + ns, wanted, values, weights)
        return cached

    def solve(self, engine: Engine, first: Evaluation, skip_implausible: bool) -> Evaluation:
        """Iterate the loads on the deflected geometry to equilibrium (module docstring).

        Poses whose linear answer is implausible are, with ``skip_implausible``, not
        iterated but flagged as refused (their numbers are the linear ones); so are,
        always, poses a cylinder cannot hold (:attr:`BatchState.dead_centre`).

        Raises:
            BoomkitError: the iteration does not converge.
        """
        # Poses a cylinder cannot hold are refused in any case (their numbers are
        # placeholders); implausible ones unless asked for.
        linear = engine.batch_state(first)
        skip = linear.implausible() if skip_implausible else linear.dead_centre
        ratios = linear.euler_ratio
        if ratios is None:
            ratios = euler_ratios(engine.tables, first.loads)
        answer, iterations = self._iterate(engine, first, skip, ratios)
        self._report_couples(engine, first, answer)
        return replace(
            first,
            loads=answer.loads,
            responses=answer.responses,
            chain=answer.chain,
            static=answer.static,
            wrench=answer.wrench,
            iterations=iterations,
            refused=skip,
            drives=engine.drives(answer.wrench, first.liMi, answer.chain, answer.responses),
        )

    def _iterate(
        self, engine: Engine, first: Evaluation, skip: np.ndarray, ratios: np.ndarray
    ) -> tuple[Answer, np.ndarray]:
        """The iteration of every pose not skipped, until each has converged.

        ``ratios`` are the links' Euler ratios of the first-order loads, (n, links).

        The state iterated is every section's displacement and rotation (from which the
        chain and the loads follow). Each iteration maps the poses still moving
        (:meth:`_map`); a pose whose error left after the map (about ρ/(1 − ρ) times
        the move of its tips and endpoint, and at least :data:`_LEAST_LEFT` of it) is
        below :data:`SECOND_ORDER_TOL` has converged (its answer is that mapped state,
        as a plain iteration's would be) and leaves the iteration. The others go on from
        Anderson's mix of their last iterates, restarted (a plain step) wherever the
        residual grew.

        The buckling probe's sideways disturbance of every pose with a link in
        compression rides along (:class:`Disturbance`): mapped in the same calls as the
        iterates, it costs the single pose no call of its own.

        Returns:
            The answer and each pose's iterations.

        Raises:
            BoomkitError: a pose does not converge, or converges to an equilibrium past
                buckling (:meth:`_probe`).
        """
        n = first.q.shape[0]
        answer = Answer(first)
        iterations = np.zeros(n, dtype=int)
        active = np.flatnonzero(~skip)
        sub = first if active.size == n else take(first, active)
        loads, state, chain, drives = sub.loads, sub.responses, sub.chain, sub.drives
        x = flatten(state, active.size)
        tips = self._tip_columns(state)
        # The endpoint's frame among the chain's (what convergence is judged on besides
        # the links' tips).
        frame = 0 if chain[3].shape[1] == 1 else engine.frame_id
        # Each pose's growth of the disturbance per iteration (NaN: not probed along).
        growth = np.full(n, np.nan)
        probe = None
        if first.check_buckling:
            probe = self._disturbance(engine, sub, loads, ratios[active])
        last_norm = np.full(active.size, np.inf)
        growing = np.zeros(active.size, dtype=np.int64)
        ratio = np.zeros(active.size)
        left = np.ones(active.size)  # the error left over the last change (see below)
        d_mapped = np.zeros((active.size, _MEMORY, x.shape[1]))
        d_residual = np.zeros_like(d_mapped)
        history = np.zeros(active.size, dtype=int)  # the columns of it filled
        prev_mapped = prev_residual = None
        change = np.zeros(active.size)
        iteration = 0
        for iteration in range(1, SECOND_ORDER_ITERATIONS + 1):
            if not active.size:
                break
            along = probe is not None and probe.rows.size
            if along:
                assert probe is not None
                loads, mapped_r, mapped, static, wrench, drives, disturbed = self._map_along(
                    engine, sub, probe, loads, x, state, chain, drives
                )
            else:
                loads, mapped_r, static, wrench, drives = self._map(
                    engine, sub, loads, state, chain
                )
                mapped = flatten(mapped_r, active.size)
            mapped_chain = engine.compose(mapped_r, sub.liMi, sub.oMi, sub.all_frames, drives)
            residual = mapped - x
            norm = np.sqrt((residual * residual).sum(axis=1))
            # Judged in one kernel call: the change of the tips and the endpoint; the
            # residual's ratio to the last one; at the second step (plain) the plain
            # iteration's contraction ρ, from which what is left of the error is about
            # ρ/(1 − ρ) times the last change, which the tolerance bounds near buckling
            # (ρ → 1) and far from it (ρ ≪ 1: a move of a few tolerances leaves a small
            # fraction of one, and converges an iteration earlier), never below a tenth
            # of the move; the poses done; the steps each residual has grown in a row.
            n_active = active.size
            change, ratio = np.empty(n_active), np.empty(n_active)
            done, grew = np.empty(n_active, dtype=bool), np.empty(n_active, dtype=bool)
            n_done, finite, stalled = _second_order.judge(
                mapped, x, tips, mapped_chain[3], chain[3], frame, norm, last_norm,
                iteration == 2, left, growing, change, ratio, done, grew, SECOND_ORDER_TOL,
                _LEAST_LEFT,
            )  # fmt: skip
            if along:
                assert probe is not None
                going = self._disturbed(probe, mapped, disturbed, tips, done)
                finished = ~going
                growth[active[probe.rows[finished]]] = probe.growth[finished]
                if not going.all():
                    probe.keep(going)
            if n_done:
                answer.put(active[done], done, loads, mapped_r, mapped_chain, static, wrench)
                iterations[active[done]] = iteration
            if not finite or stalled:
                break
            if n_done == n_active:
                active = active[:0]
                break
            # Anderson's history: the differences of successive maps and residuals,
            # cleared where the residual grew (a plain step from there).
            if prev_mapped is not None:
                slot = (iteration - 2) % _MEMORY
                d_mapped[:, slot] = mapped - prev_mapped
                d_residual[:, slot] = residual - prev_residual
                history = np.minimum(history + 1, _MEMORY)
            if grew.any():
                d_mapped[grew] = 0.0
                d_residual[grew] = 0.0
                history[grew] = 0
            if n_done:
                keep = ~done
                active, sub = active[keep], take(sub, keep)
                loads = [ld.select(keep) for ld in loads]
                mapped_r = [Response(r.x[keep], r.disp[keep], r.rot[keep]) for r in mapped_r]
                mapped_chain = take_chain(mapped_chain, keep)
                drives = take_drives(drives, keep)
                mapped, residual, norm = mapped[keep], residual[keep], norm[keep]
                d_mapped, d_residual, history = d_mapped[keep], d_residual[keep], history[keep]
                growing, ratio, left = growing[keep], ratio[keep], left[keep]
                if probe is not None:
                    # The disturbed rows of poses gone have gone with them.
                    probe.renumber((np.cumsum(keep) - 1)[probe.rows])
            prev_mapped, prev_residual, last_norm = mapped, residual, norm
            mixing = history > 0
            if not mixing.any():
                x, state, chain = mapped, mapped_r, mapped_chain
                continue
            # Anderson's mix where the history has columns, a plain step elsewhere.
            x = anderson(mapped, residual, d_mapped, d_residual, history)
            state = unflatten(x, mapped_r)
            chain = engine.compose(state, sub.liMi, sub.oMi, sub.all_frames, drives)
        if active.size:
            bad = int(np.argmax(np.where(np.isfinite(change), change, np.inf)))
            pose = int(active[bad])
            if growing[bad] >= 3 and np.isfinite(ratio[bad]):
                raise BoomkitError(self._buckled(engine, loads, bad, pose, float(ratio[bad])))
            raise BoomkitError(
                f"second-order statics do not converge at pose {pose} (the endpoint still "
                f"moves {change[bad]:.3g} m per iteration after {iteration}): the boom is too "
                "soft for its loads, or near buckling; check the EI values and the loads, or "
                "use --theory linear"
            )
        answer.finish()
        if first.check_buckling:
            self._refuse_buckled(engine, first, skip, answer, growth)
        return answer, iterations

    def _map_along(
        self,
        engine: Engine,
        sub: Evaluation,
        probe: Disturbance,
        loads: Sequence[LinkLoads],
        x: np.ndarray,
        state: Sequence[Response],
        chain: Chain,
        drives: DriveForces | None,
    ) -> tuple[
        list[LinkLoads],
        list[Response],
        np.ndarray,
        np.ndarray,
        np.ndarray,
        DriveForces | None,
        np.ndarray,
    ]:
        """:meth:`_map` of the iterates and of their disturbed states (:class:`Disturbance`).

        A few poses are mapped in one call (its cost is the calls', not the poses'):
        the iterates' state ``x`` and the disturbed ones stacked into one flat state,
        their loads and drives' forces those of the last such call; many in two (the
        same work without copying the iterates into one stack).

        Returns:
            :meth:`_map`'s results of the iterates (their mapped state also flat, after
            the responses), and the disturbed states' mapped state, flat.
        """
        rows, na = probe.rows, sub.q.shape[0]
        stacked = na + rows.size <= _STACKED
        # Every pose disturbed (the usual case): no copies of their iterates' rows.
        every = rows.size == na
        if probe.geometry is None:
            at = probe.at = np.concatenate([np.arange(na), rows]) if stacked else rows
            probe.geometry = sub if not stacked and every else rigid(sub, at)
            # The section positions of the rows mapped (the state's layout); stacked,
            # their state a buffer they are views of, written at each map.
            probe.like = [Response(r.x[at], r.disp, r.rot) for r in state]
            if stacked:
                probe.buffer = np.empty((at.size, x.shape[1]))
                probe.like = unflatten(probe.buffer, probe.like)
        geometry = probe.geometry
        if not stacked:
            d_state = unflatten((x if every else x[rows]) + probe.delta, probe.like)
            d_loads, d_drives = probe.own(loads, drives, every)
            d_chain = engine.compose(d_state, geometry.liMi, geometry.oMi, sub.all_frames, d_drives)
            out = self._map(engine, sub, loads, state, chain)
            d_out = self._map(engine, geometry, d_loads, d_state, d_chain)
            probe.loads, probe.drives = d_out[0], d_out[4]
            return (
                *out[:2], flatten(out[1], na), *out[2:], flatten(d_out[1], rows.size)
            )  # fmt: skip
        # The iterates, then the disturbed states, into the buffer their views read.
        buffer, s_state = probe.buffer, probe.like
        buffer[:na] = x
        np.add(x if every else x[rows], probe.delta, out=buffer[na:])
        s_loads: Sequence[LinkLoads] | None = probe.stacked
        s_drives, s_rows = probe.stacked_drives, None
        if s_loads is None:
            if probe.loads is None:
                # Before their first map, the disturbed states' loads are their
                # iterates': read in place (their rows of the iterates' loads).
                s_loads, s_rows = loads, probe.at
                d_drives = drives if every else take_drives(drives, rows)
            else:
                d_loads, d_drives = probe.own(loads, drives, every)
                s_loads = cat_loads(loads, d_loads)
            s_drives = cat_drives(drives, d_drives)
        s_chain = engine.compose(s_state, geometry.liMi, geometry.oMi, sub.all_frames, s_drives)
        assert s_loads is not None
        out = self._map(engine, geometry, s_loads, s_state, s_chain, s_rows)
        probe.stacked, probe.stacked_drives, probe.na = out[0], out[4], na
        mapped = flatten(out[1], na + rows.size)
        # Views, not copies: the iterates first, the disturbed rows after them.
        head = slice(0, na)
        return (
            [ld.select(head) for ld in out[0]],
            take_rows(out[1], head),
            mapped[head],
            out[2][head],
            out[3][head],
            take_drives(out[4], head),
            mapped[na:],
        )

    def _map(
        self,
        engine: Engine,
        first: Evaluation | Geometry,
        loads: Sequence[LinkLoads],
        responses: Sequence[Response],
        chain: Chain,
        rows: np.ndarray | None = None,
    ) -> tuple[list[LinkLoads], list[Response], np.ndarray, np.ndarray, DriveForces | None]:
        """One iteration: the loads on the geometry of ``responses`` (and its ``chain``).

        Args:
            engine: the engine.
            first: the poses' evaluation, or their rigid geometry.
            loads: the loads of the last iteration (their displaced weight and
                point loads give the extra moments at the joints).
            responses: the deflection to load.
            chain: its deflected chain.
            rows: each pose's row of ``loads``, (n,) int64; ``None``: its own.

        Returns:
            The loads, their responses (the beam-column effect of ``responses``
            included), the static torques, the joint wrenches and the drives' forces
            (the cylinders between their attachments on the bent links).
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
            nc, nf, ns, _, npt = engine.counts(k, key, points[k])
            # Σⱼ Wⱼ L u(xⱼ) × q(xⱼ) over the Gauss nodes, plus Σₐ uₐ × Fₐ of the point
            # loads (the child joints' forces excluded: `bent` has them), turned by jRb.
            _second_order.displaced(
                r.disp, nc + nf + ns, spans[:, k], ld.q_root, ld.q_tip, ld.ramps,
                ld.ramp_positions, ld.forces, nc, npt, _GAUSS_F, _GAUSS_W, t.link.jRb,
                t.link.joint_id, extra, rows,
            )  # fmt: skip
        fext = external_wrenches(case, oD)
        fext = extra if fext is None else fext + extra
        _, static, wrench = engine.vector.statics(q, bent, oD, fext)
        # The cylinders between their attachments on the bent links.
        drives = engine.drives(wrench, liMi, chain, responses)
        # Child wrenches turned by the bent sections, applied at their span points.
        mixed = bent.copy()
        mixed[..., :3, 3] = liMi[..., :3, 3]
        base = beam_loads(case, mixed, oD, wrench, spans, drives)
        # Zero couples at the nodes: the beam-column moment is integrated (:meth:`_bend`).
        new_loads = [self.with_couples(ld, spans[:, k]) for k, ld in enumerate(base)]
        self._deferred = True
        try:
            linear = engine.responses(new_loads, points, spans, liMi, key, None)
        finally:
            self._deferred = False
        new_responses = [
            self._bend(engine, k, key, ld, old, r, spans[:, k], points[k])
            for k, (ld, old, r) in enumerate(zip(new_loads, responses, linear, strict=True))
        ]
        return new_loads, new_responses, static, wrench, drives

    def _report_couples(self, engine: Engine, first: Evaluation, answer: Answer) -> None:
        """The beam-column moment as couples at the nodes of the answer's loads.

        Their loads carry zero couples while iterating (the response integrates the
        moment): what reads the loads — the stresses, the reported loads — sees the
        beam-column moment as its quadrature at the nodes, w L u′(ξ) × V(ξ) in the beam
        frame, V(ξ) the resultant of the loads outboard of ξ (ramps included: the point
        forces beyond it and the distributed load from ξ to L), u′ = (0, v′, w′) the
        slope of the deflection; the response integrates the moment itself
        (:meth:`_bend`). One kernel call a link, written into its loads' last moments.
        """
        for k, (ld, r) in enumerate(zip(answer.loads, answer.responses, strict=True)):
            nc, nf, ns, _, _ = engine.counts(k, first.key, ld.positions.shape[1])
            _second_order.couples(
                r.rot, nc + nf + ns, first.spans[:, k], ld.length, ld.q_root, ld.q_tip,
                ld.ramps, ld.ramp_positions, ld.forces, ld.positions, _GAUSS_F, _GAUSS_W,
                ld.moments,
            )  # fmt: skip

    def _bend(
        self,
        engine: Engine,
        k: int,
        key: tuple[float, ...],
        loads: LinkLoads,
        deflected: Response,
        linear: Response,
        L: np.ndarray,
        points: int,
    ) -> Response:
        """Link ``k``'s response: first order's plus the beam-column moment's, shortened.

        Args:
            engine: the engine.
            k: the link's index.
            key: the sensor fractions.
            loads: its loads.
            deflected: the deflection whose slopes the loads act through.
            linear: the first-order response to ``loads``.
            L: its span [m], (n,).
            points: its point loads from the load case (the child joints first).
        """
        fixed = k in engine.case.tabulated
        plan = self._plans.get((k, key, points)) if fixed else None
        if plan is None:
            plan = self._bend_plan(engine, k, key, loads, linear, L, points, fixed)
            if fixed:
                self._plans[(k, key, points)] = plan
        g0, loaded, maps, stiff, wanted, values, weights = plan
        n, sections = linear.disp.shape[:2]
        disp, rot = np.empty((n, sections, 3)), np.empty((n, sections, 3))
        # The beam-column response added to first order's, then shortened: one call.
        _second_order.bend(
            deflected.rot, g0, L, loads.q_root, loads.q_tip, loads.forces, loaded,
            loads.ramps, maps, stiff, _GAUSS_FIT,  # no ramps but where tapered
            linear.disp, linear.rot, linear.x, wanted, values, weights, disp, rot,
        )  # fmt: skip
        return Response(linear.x, disp, rot)

    def _bend_plan(
        self,
        engine: Engine,
        k: int,
        key: tuple[float, ...],
        loads: LinkLoads,
        linear: Response,
        L: np.ndarray,
        points: int,
        fixed: bool,
    ) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What :meth:`_bend` passes the kernel besides the loads and responses.

        The first node's section, the point loads displaced, the beam-column map and
        its stiffnesses, the shortening's layout (:meth:`_layout`); a fixed-geometry
        link's the same in every pose (:meth:`_bend` keeps them).
        """
        nc, nf, ns, _, _ = engine.counts(k, key, points)
        # The load case's point loads and the cylinders' forces (also displaced).
        loaded = points + engine.tables[k].inputs.drives
        stiffness = engine.tables[k].stiffness
        # A tapered section or a load following a tapered area: the map with the
        # compliance inside, by quadrature (:func:`tapered_basis`).
        tapered = isinstance(stiffness, TaperedStiffness) or bool(loads.ramps.shape[1])
        # A fixed-geometry link's sections and loads sit where they sit in every pose.
        f, alpha = linear.x / L[:, None], loads.positions[:, :loaded] / L[:, None]
        rho = loads.ramp_positions / L[:, None]
        where: np.ndarray | TaperedBasis
        if tapered:
            where = (
                tapered_basis(stiffness, f[0], alpha[0], rho[0])
                if fixed
                else self._tapered_basis(stiffness, f, alpha, rho)
            )
        else:
            where = basis(f[0], alpha[0]) if fixed else basis(f, alpha)
        maps, stiff = kernel_map(stiffness, where)
        _, wanted, values, weights = self._layout(engine, k, key, linear.x, L, fixed)
        return nc + nf + ns, loaded, maps, stiff, wanted, values, weights

    @staticmethod
    def _tapered_basis(
        stiffness: BeamStiffness, f: np.ndarray, alpha: np.ndarray, rho: np.ndarray
    ) -> TaperedBasis:
        """:func:`tapered_basis` per pose (a link whose geometry moves), in chunks.

        The quadrature's arrays are a few hundred nodes per term and section: chunks of
        :data:`_CHUNK` poses bound the memory.
        """
        parts = [
            tapered_basis(stiffness, f[i : i + _CHUNK], alpha[i : i + _CHUNK], rho[i : i + _CHUNK])
            for i in range(0, f.shape[0], _CHUNK)
        ]
        return TaperedBasis(np.concatenate([p.maps for p in parts]))

    def _disturbance(
        self, engine: Engine, sub: Evaluation, loads: Sequence[LinkLoads], ratios: np.ndarray
    ) -> Disturbance | None:
        """The sideways disturbance of every pose with a link in compression, to map along.

        ``ratios`` are its links' Euler ratios of ``loads`` (first order's), (n, links).

        ``None`` where no pose has one (their answers' loads are judged again at the
        end: :meth:`_refuse_buckled`).
        """
        rows = np.flatnonzero((ratios > 0.0).any(axis=1))
        if not rows.size:
            return None
        # Every link of fixed geometry: the disturbance, a response to loads set by the
        # spans and stiffnesses alone, is the same in every pose (kept per sensor key).
        fixed = all(k in engine.case.tabulated for k in range(len(engine.tables)))
        row = self._lateral_rows.get(sub.key) if fixed else None
        if row is not None:
            return Disturbance(rows, row[None].repeat(rows.size, axis=0))
        some = rows.size < sub.q.shape[0]
        part = rigid(sub, rows) if some else sub
        lateral = self._lateral(engine, part, [ld.select(rows) for ld in loads] if some else loads)
        delta = flatten(lateral, rows.size)
        if fixed:
            self._lateral_rows[sub.key] = delta[0].copy()
        return Disturbance(rows, delta)

    def _disturbed(
        self,
        probe: Disturbance,
        mapped: np.ndarray,
        disturbed: np.ndarray,
        tips: np.ndarray,
        done: np.ndarray,
    ) -> np.ndarray:
        """One step of the disturbances (:class:`Disturbance`): which of them go on.

        ``mapped`` and ``disturbed`` are the mapped states of the iterates and of the
        disturbed ones, flat; ``tips`` the columns of the links' own tips.

        Their growth over the second step (the size of each link's own tip's
        disturbance, as :meth:`_probe` measures it) is the probe's ρ; a pose whose
        iterate has converged at the first map gets none (``NaN``: :meth:`_probe`
        takes it from its answer). A pose still iterating whose ρ is at least
        :data:`_NEAR` goes on being disturbed (its last step, nearest its answer,
        judges it), the disturbance scaled back to its first size.
        """
        rows, m = probe.rows, probe.rows.size
        delta, size, growth = np.empty(disturbed.shape), np.empty(m), np.empty(m)
        going = np.empty(m, dtype=bool)
        probe.steps += 1
        # One kernel call: the mapped disturbance, its tips' largest move, its growth,
        # which go on; from the second step scaled back to the first size.
        if _second_order.probe_step(
            disturbed, mapped, rows, tips, probe.first, done, probe.steps, _NEAR,
            delta, size, growth, going,
        ):  # fmt: skip
            # The next disturbance (most end at their second step).
            probe.delta = delta
        if probe.steps == 1:
            probe.first = size
        probe.growth = growth
        return going

    def _refuse_buckled(
        self,
        engine: Engine,
        first: Evaluation,
        skip: np.ndarray,
        answer: Answer,
        growth: np.ndarray,
    ) -> None:
        """Refuse an equilibrium past buckling (:meth:`_probe`), whatever the loads excite.

        Every converged pose with a link in compression is judged: by the growth of the
        disturbance mapped along its iteration, or where it has none, by :meth:`_probe`.

        Raises:
            BoomkitError: a pose past buckling (ρ ≥ 1), the first of them.
        """
        judged = growth[~skip]
        if not (judged >= 1.0).any() and not np.isnan(judged).any():
            # Every pose iterated has a growth below one: none is past buckling,
            # whatever its answer's compression (the usual case: no loads to judge).
            return
        compressed = (euler_ratios(engine.tables, answer.loads) > 0.0).any(axis=1) & ~skip
        rho = np.where(compressed, growth, np.nan)
        rest = compressed & np.isnan(growth)
        if rest.any():
            rho[rest] = self._probe(engine, first, np.flatnonzero(rest), answer)
        past = np.flatnonzero(rho >= 1.0)
        if past.size:
            i = int(past[0])
            raise BoomkitError(self._buckled(engine, answer.loads, i, i, float(rho[i])))

    def _lateral(
        self, engine: Engine, sub: Evaluation | Geometry, loads: Sequence[LinkLoads]
    ) -> list[Response]:
        """The probe's disturbance, in both bending directions.

        The response to a lateral load bending every tip by :data:`_PROBE` of its span.
        """
        spans = sub.spans
        lateral_loads = []
        for k, (t, ld) in enumerate(zip(engine.tables, loads, strict=True)):
            # The uniform load q that bends a cantilever's tip by δ is 8 EI δ / L⁴ (none
            # along the span: 0 times the positive scale).
            stiffness = np.array([0.0, t.stiffness.EI, t.stiffness.EI_lateral])
            lateral = (8.0 * _PROBE / spans[:, k] ** 3)[:, None] * stiffness
            zero = np.zeros_like(ld.forces)
            # The engine's own shapes: no checks.
            lateral_loads.append(
                LinkLoads.trusted(
                    length=ld.length,
                    q_root=lateral,
                    q_tip=lateral,
                    forces=zero,
                    moments=zero,
                    positions=ld.positions,
                    ramps=np.zeros_like(ld.ramps),
                    ramp_positions=ld.ramp_positions,
                )
            )
        # The disturbance's response is linear in it (its shortening, of second order
        # in 1e-4, is left out).
        self._deferred = True
        try:
            return engine.responses(lateral_loads, sub.points, spans, sub.liMi, sub.key, None)
        finally:
            self._deferred = False

    def _probe(
        self, engine: Engine, first: Evaluation, at: np.ndarray, answer: Answer
    ) -> np.ndarray:
        """The growth ρ of a sideways disturbance of the answers of the poses ``at``, (m,).

        The iteration only sees the instability its loads excite: a column exactly
        vertical, or any boom sideways out of the plane its loads act in, has no lateral
        load, and its unstable straight equilibrium converges at once (and an
        accelerated iteration may converge to an unstable equilibrium even where the
        loads excite it). So every converged pose with a link in compression is disturbed
        sideways in both bending directions (:meth:`_lateral`), and the disturbance
        followed for two plain iterations: it shrinks by the factor ρ per iteration (the
        compression over the critical load, for the mode it excites most) while the
        equilibrium is stable, and grows when ρ ≥ 1 (``inf`` where it is not finite).
        The iteration maps this disturbance along with its iterates
        (:class:`Disturbance`); this takes it from the answer where it could not (a
        pose converged at its first map, or compressed only in its answer).
        """
        loads: Sequence[LinkLoads] = answer.loads
        responses: Sequence[Response] = answer.responses
        sub = first
        if at.size < first.q.shape[0]:
            sub = take(first, at)
            loads = [ld.select(at) for ld in loads]
            responses = take_rows(responses, at)
        bent = self._lateral(engine, sub, loads)
        # Judged on the links' own tips (the endpoint moves with them): no chain of the
        # last map is needed.
        start = self._tips(responses)
        s_responses = [
            Response(r.x, r.disp + b.disp, r.rot + b.rot)
            for r, b in zip(responses, bent, strict=True)
        ]
        chain = answer.chain if at.size == first.q.shape[0] else take_chain(answer.chain, at)
        drives = engine.drives(answer.wrench[at], sub.liMi, chain, responses)
        s_chain = engine.compose(s_responses, sub.liMi, sub.oMi, sub.all_frames, drives)
        s_loads, s_responses, _, _, drives = self._map(engine, sub, loads, s_responses, s_chain)
        sizes = [np.abs(self._tips(s_responses) - start).max(axis=1)]
        s_chain = engine.compose(s_responses, sub.liMi, sub.oMi, sub.all_frames, drives)
        _, s_responses, _, _, _ = self._map(engine, sub, s_loads, s_responses, s_chain)
        sizes.append(np.abs(self._tips(s_responses) - start).max(axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = sizes[1] / sizes[0]
        return np.where(np.isfinite(rho), rho, np.inf)

    @staticmethod
    def _buckled(
        engine: Engine, loads: Sequence[LinkLoads], index: int, pose: int, rho: float
    ) -> str:
        """The one-line refusal of pose ``pose`` (``index`` in ``loads``), past buckling."""
        ratios = euler_ratios(engine.tables, loads)[index]
        k = int(np.argmax(ratios))
        return (
            f"pose {pose} is past buckling: in second-order statics a small sideways "
            f"disturbance grows {rho:.3g}-fold per iteration (≥ 1: the compression exceeds "
            f"the boom's critical load; the most compressed link, "
            f"'{engine.tables[k].link.name}', carries {ratios[k]:.3g} times the Euler load it "
            "would have clamped at its joint); lighten the loads or stiffen the "
            "links (--theory linear ignores buckling)"
        )

    @staticmethod
    def _tips(responses: Sequence[Response]) -> np.ndarray:
        """Every link's own tip displacement, (n, 3 l)."""
        return np.concatenate([r.disp[:, -1] for r in responses], axis=1)

    @staticmethod
    def _tip_columns(responses: Sequence[Response]) -> np.ndarray:
        """Where :meth:`_tips` sits in the flat state (:func:`flatten`), (3 l,)."""
        columns: list[int] = []
        at = 0
        for r in responses:
            size = r.disp.shape[1] * r.disp.shape[2]
            columns.extend(range(at + size - 3, at + size))
            at += 2 * size
        return np.array(columns, dtype=np.int64)
