"""The search for a hand (docs/decisions/hand-design.md): the candidates of
`hand_design` scored at the grasp's own poses, then the best few of each
finger over the motion, the fingers chosen jointly by greedy placement and
coordinate ascent of the worst ratio (`design_hand`); a designed hand
checked over another motion (`hand_score`) and its measures
(`hand_measures`, scripts/hand_set.py)."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis.grasp import Grasp
from rolldrake.simulation.plant.hand import HandError
from rolldrake.simulation.plant.hand_design import (
    LIMIT_SPAN,
    Candidate,
    FingerDesign,
    GeneratedHand,
    Motion,
    candidates,
    evaluate,
    gap_text,
    pair_gap,
    quick_postures,
)


def quality(ratios) -> float:
    """Tie-break between candidates of equal worst ratio: the mean log of the ratios (capped at 10)."""
    return 1e-3 * float(np.mean(np.log(np.clip(ratios, 1e-6, 10.0))))


def extremes(p_B: np.ndarray) -> np.ndarray:
    """The first sample and those where a coordinate of p_B is at its least or greatest over the motion."""
    idx = np.unique(np.concatenate([[0], np.argmin(p_B, axis=0), np.argmax(p_B, axis=0)]))
    return p_B[idx]


def nominal_motion(grasp: Grasp) -> Motion:
    return Motion(np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])[None, :])


def search(cands: list[list[Candidate]], margin: float, start: dict | None = None):
    """Coordinate ascent from `start` (a choice per finger) when given, then
    greedy placement (fingers with the fewest feasible candidates first)
    followed by coordinate ascent, from two orders; (choice, per-finger
    score, pair, local) of the best, pair(j, k, ck) the clearance ratios of
    j's candidates to finger k's candidate ck."""
    n = len(cands)
    self_score = [np.array([c.score for c in cs]) for cs in cands]
    tie = [np.array([quality([v[0] for v in c.terms.values()]) for c in cs]) for cs in cands]
    cache: dict = {}

    def pair(j, k, ck):
        if (j, k, ck) not in cache:
            cache[(j, k, ck)] = pair_gap(cands[j], cands[k][ck]) / margin
        return cache[(j, k, ck)]

    def local(j, choice):
        v = self_score[j].copy()
        for k, ck in choice.items():
            if k != j:
                v = np.minimum(v, pair(j, k, ck))
        return v

    best = None
    orders = [sorted(range(n), key=lambda j: int(np.sum(self_score[j] >= 1.0))), list(range(n))]
    for order in ([list(range(n))] if start else []) + orders:
        choice: dict = dict(start) if start and best is None else {}
        for j in order:
            if j not in choice:
                choice[j] = int(np.argmax(local(j, choice) + tie[j]))
        for _ in range(10):
            changed = False
            for j in order:
                v = local(j, choice) + tie[j]
                b = int(np.argmax(v))
                if v[b] > v[choice[j]] + 1e-12:
                    choice[j], changed = b, True
            if not changed:
                break
        scores = {j: float(local(j, choice)[choice[j]]) for j in range(n)}
        if best is None or min(scores.values()) > min(best[1].values()):
            best = (dict(choice), scores)
        if min(scores.values()) >= 1.0:
            break
    return best[0], best[1], pair, local


#: Stage 2 re-scores this many of each finger's best stage-1 candidates over the motion, then more.
SHORTLISTS = (8, 24)


def design_hand(grasp: Grasp, gen: GeneratedHand, motion: Motion | None = None) -> list[FingerDesign]:
    """The hand for `grasp` and `motion` (the grasp's own poses when None).
    Stage 1 scores every candidate at the grasp's own poses and searches
    (`search`); stage 2 re-scores each finger's SHORTLISTS best candidates
    (given stage 1's other fingers) over the motion and searches again,
    longer lists when no hand is found. Raises HandError naming the finger
    that cannot be placed and what blocks it."""
    if gen.joints < 2:
        raise HandError(
            f"generated_hand.joints: a planar finger needs at least two joints (Section IX), got {gen.joints}"
        )
    margin = gen.clearance * min(o.radius for o in grasp.objects)
    n = len(grasp.finger_contacts)
    motion = motion or nominal_motion(grasp)
    # stage 1 at the motion's extreme poses, the postures by Newton steps from the nominal (`quick_postures`)
    quick = Motion(extremes(motion.p_B))
    cands = []
    for j in range(n):
        ds = candidates(grasp, j, gen)
        Q = quick_postures(ds, grasp, j, quick.p_B)
        cands.append([evaluate(d, grasp, j, quick, gen, margin, q=Q[c]) for c, d in enumerate(ds)])
    cands = [[c for c in cs if c is not None] or cs[:0] for cs in cands]
    empty = [j for j in range(n) if not cands[j]]
    if empty:
        raise HandError(f"finger {grasp.finger_contacts[empty[0]].finger}: no candidate finger can follow the motion")
    choice, scores, pair, local = search(cands, margin)
    if len(motion.p_B) > 1:
        ranked = [np.argsort(-local(j, choice), kind="stable") for j in range(n)]
        first = dict(choice)  # stage 1's hand: the first start of stage 2
        scored: dict = {}
        for size in SHORTLISTS:
            picks = [[int(i) for i in ranked[j][:size]] for j in range(n)]
            for j in range(n):
                for i in picks[j]:
                    if (j, i) not in scored:
                        scored[(j, i)] = evaluate(cands[j][i].shape, grasp, j, motion, gen, margin)
            picks = [[i for i in picks[j] if scored[(j, i)] is not None] for j in range(n)]
            empty = [j for j in range(n) if not picks[j]]
            if empty:
                if size == SHORTLISTS[-1]:
                    raise HandError(
                        f"finger {grasp.finger_contacts[empty[0]].finger}: no candidate finger can follow the motion"
                    )
                continue
            sub = [[scored[(j, i)] for i in picks[j]] for j in range(n)]
            start = {j: picks[j].index(first[j]) for j in range(n) if first[j] in picks[j]}
            choice, scores, pair, local = search(sub, margin, start if len(start) == n else None)
            if min(scores.values()) >= 1.0:
                break
        cands = sub
    worst = min(scores, key=scores.get)
    if scores[worst] < 1.0:
        raise HandError(_why(grasp, gen, cands, choice, worst, margin, pair))
    return [cands[j][choice[j]].design for j in range(n)]


def hand_score(designs: list[FingerDesign], grasp: Grasp, gen: GeneratedHand, motion: Motion) -> float:
    """The worst ratio of a designed hand over a motion (pads as they are); >= 1: it meets every requirement."""
    margin = gen.clearance * min(o.radius for o in grasp.objects)
    cands = [evaluate(d, grasp, j, motion, gen, margin, resize=False) for j, d in enumerate(designs)]
    if any(c is None for c in cands):
        return -np.inf
    worst = min(c.score for c in cands)
    for j in range(len(cands)):
        for k in range(j + 1, len(cands)):
            worst = min(worst, float(pair_gap([cands[j]], cands[k])[0]) / margin)
    return worst


def hand_measures(designs: list[FingerDesign], grasp: Grasp, gen: GeneratedHand, motion: Motion) -> dict:
    """The hand's worst values over the motion: least clearance [mm] (to objects, own links and other fingers),
    least sigma_min(J_F) / reach, largest joint travel [deg], least distance of a contact from its pad's end [mm]."""
    margin = gen.clearance * min(o.radius for o in grasp.objects)
    cands = [evaluate(d, grasp, j, motion, gen, margin, resize=False) for j, d in enumerate(designs)]
    if any(c is None for c in cands):
        return {"follows_motion": False}
    gap = min(c.terms["clearance"][0] for c in cands)
    for j in range(len(cands)):
        for k in range(j + 1, len(cands)):
            gap = min(gap, float(pair_gap([cands[j]], cands[k])[0]) / margin)
    lim = min(c.terms["limits"][0] for c in cands)
    return {
        "follows_motion": True,
        "min_clearance_mm": round(gap * margin * 1e3, 3),
        "clearance_required_mm": round(margin * 1e3, 3),
        "min_sigma_over_reach": round(min(c.terms["J_F"][0] for c in cands) * gen.min_sigma, 4),
        "max_joint_travel_deg": round(float(np.degrees(LIMIT_SPAN - lim * 0.5 * LIMIT_SPAN)), 2),
        "min_pad_end_mm": round(min(c.terms["pad"][0] * gen.pad_margin * c.design.scale for c in cands) * 1e3, 3),
        "pad_lengths_mm": [round(d.pad_length * 1e3, 2) for d in designs],
        "score": round(min(gap, *(min(c.terms[t][0] for t in ("clearance", "J_F", "limits")) for c in cands)), 3),
    }


def _why(grasp, gen, cands, choice, j, margin, pair) -> str:
    """One line: what blocks finger j's best candidate."""
    name = grasp.finger_contacts[j].finger
    c = cands[j][choice[j]]
    terms = dict(c.terms)
    for k, ck in choice.items():
        if k != j:
            g = float(pair(j, k, ck)[choice[j]])
            terms[f"finger {k}"] = (g, gap_text(g * margin, f"finger {grasp.finger_contacts[k].finger}"))
    key = min(terms, key=lambda t: terms[t][0])
    need = {
        "J_F": f"sigma_min(J_F)/reach >= {gen.min_sigma:g}",
        "limits": f"joints within {np.degrees(LIMIT_SPAN / 2):.0f} deg of nominal",
        "pad": f"the contact {gen.pad_margin:g} x radius inside the pad's ends",
    }.get(key, f"{margin * 1e3:.2f} mm clearance")
    found = terms[key][1]
    return (
        f"finger {name}: none of its {len(cands[j])} candidate {gen.joints}-joint fingers scored over the motion "
        f"meets {need}; the best found is {found}"
    )
