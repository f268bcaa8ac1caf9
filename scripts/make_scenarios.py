"""Author the shipped scenario library (src/parasafe/experiments/scenarios/*.toml).

For each contact the task motion is chosen so that the intended body is the
first to touch the obstacle (checked kinematically with sim.placement), with
the contact point moving as squarely as possible into the obstacle:
  - link collisions: the straight platform motion (from the home pose, 0.12 m)
    whose direction maximises the normal speed of the link point at s;
  - clampings: the motion that closes the elbow of the chain while its link 1
    stays nearly still (platform velocity in the null space of the qa_i row of
    J_qx), so the object resting against link 1 is squeezed by link 2. The object is
    the ISO/TS 15066 hand held by the person's arm (the defaults of sim.obstacles: a
    1 N/mm arm), and, as the arm's range, held by 5 and 20 N/mm arms and fixed on
    ground (ARMS); collisions stand against the paper's 10 N/mm fixture (PAPER_FIXTURE).
Run: python scripts/make_scenarios.py  (rewrites the files; review the diff)
     python scripts/make_scenarios.py --check  (exit 1 when the shipped files are not what it authors)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import parasafe
from parasafe.control.trajectory import plan_point_to_point
from parasafe.sim.placement import body_gaps, elbow_closing_goal, first_contact, place_collision

OUT = Path(__file__).resolve().parents[1] / "src" / "parasafe" / "experiments" / "scenarios"
# collisions reproduce the paper against its force-sensor fixture: 10 N/mm against ground makes the
# 50 N peak of Fig. 8a at 0.25 m/s (docs/design.md); clampings are a person's hand (the defaults: the
# ISO/TS 15066 hand, 75 N/mm, 0.6 kg, held by a 1 N/mm arm; sim.obstacles)
PAPER_FIXTURE = {"mount": "fixed", "stiffness": 10.0}
# (name suffix, [obstacle] keys, what) of the clamped hand's mounts: held by a 1 N/mm arm (the default),
# a 5 and a 20 N/mm arm, and fixed on ground
ARMS = (
    ("", {}, "a held hand"),
    ("_arm5", {"anchor_stiffness": 5.0}, "a hand held by a 5 N/mm arm"),
    ("_arm20", {"anchor_stiffness": 20.0}, "a hand held by a 20 N/mm arm"),
    ("_fixed", {"mount": "fixed"}, "a hand fixed on ground"),
)
robot = parasafe.load_robot()
HOME = np.zeros(3)
LIBRARY: dict[str, str] = {}  # file name -> text, as write() authors them


def fmt(v):
    return "[" + ", ".join(f"{x:.4f}" for x in v) + "]"


def write(name, description, start, goal, speed, duration, obstacle: dict | None, reaction: dict, motion=None):
    lines = [
        f'description = "{description}"',
        f"duration = {duration}",
        "",
        "[motion]",
        f"start = {fmt(start)}",
        f"goal = {fmt(goal)}",
        f"speed = {speed}",
    ] + [f"{k} = {v!r}".replace("'", '"') for k, v in (motion or {}).items()]
    if obstacle:
        lines += ["", "[obstacle]"] + [f"{k} = {v!r}".replace("'", '"') for k, v in obstacle.items()]
    lines += ["", "[controller.reaction]"] + [f"{k} = {v!r}".replace("'", '"') for k, v in reaction.items()]
    LIBRARY[f"{name}.toml"] = "\n".join(lines) + "\n"


def link_motion(chain, link, s, speed, length=0.12, at=0.5):
    best = None
    for ang in np.deg2rad(np.arange(0, 360, 10)):
        d = np.array([np.cos(ang), np.sin(ang), 0.0])
        goal = HOME + length * d
        try:
            robot.inverse_kinematics(goal)
            task = plan_point_to_point(HOME, goal, speed)
            pos = place_collision(robot, task, "link", 0.02, chain, link, s, at)
        except parasafe.ParasafeError:
            continue
        t, bodies = first_contact(robot, task, pos, 0.02)
        if bodies != [f"chain{chain}_link{link}"] or t is None:
            continue
        x_at = task.at(task.start_time + at * task.duration)[0]
        gaps = body_gaps(robot, x_at, pos, 0.02)
        others = min(g for b, g in gaps.items() if b != f"chain{chain}_link{link}")
        if others < 0.03:  # another body within 3 cm at the contact: ambiguous
            continue
        qx = robot.inverse_kinematics(x_at)
        v = robot.contact_jacobian(qx, x_at, chain, link, s) @ (d * speed)
        score = np.linalg.norm(v)
        if best is None or score > best[0]:
            best = (score, goal)
    if best is None:
        raise RuntimeError(f"no motion found for chain {chain} link {link}")
    return best[1]


def fraction_before_goal(start, goal, speed, remaining):
    """Fraction of the motion's duration at which the platform is ``remaining`` m before the goal."""
    task = plan_point_to_point(start, goal, speed)
    ts = np.linspace(task.start_time, task.start_time + task.duration, 4001)
    left = np.array([np.linalg.norm(goal[:2] - task.at(t)[0][:2]) for t in ts])
    k = int(np.argmax(left <= remaining))
    speed_there = np.linalg.norm(task.at(ts[k])[1][:2])
    assert speed_there > 0.99 * speed, "contact would not happen at full speed"
    return float((ts[k] - task.start_time) / task.duration)


def author() -> None:
    for speed in (0.05, 0.25, 0.42):
        write(
            f"free_motion_{speed}",
            f"Free motion at {speed} m/s: no contact, no detection allowed",
            [0, -0.10, 0],
            [0, 0.15, 0],
            speed,
            1.0 + 0.25 / speed,
            None,
            {"strategy": "auto"},
        )
    for speed in (1.0, 1.5):  # beyond the paper: the authors' later work goes to 1.5 m/s
        write(
            f"free_motion_{speed}",
            f"Free motion at {speed} m/s over 0.4 m: no contact, no detection allowed",
            [0, -0.20, 0],
            [0, 0.20, 0],
            speed,
            1.5,
            None,
            {"strategy": "auto"},
        )
    write(
        "free_motion_diagonal_0.42",
        "Free diagonal motion with rotation at 0.42 m/s",
        [-0.10, -0.10, -10.0],
        [0.12, 0.10, 10.0],
        0.42,
        1.8,
        None,
        {"strategy": "auto"},
    )
    for speed in (0.25, 0.4):
        # contact at full speed, 40 mm (60 mm at 0.4 m/s, which needs 50 mm to brake) before the
        # goal: without a reaction the impedance then presses with ~60 N (~100 N) (2 N/mm in
        # series with the obstacle), within the motors' torque
        start, goal = np.array([0, -0.10, 0.0]), np.array([0, 0.15, 0.0])
        write(
            f"platform_collision_{speed}",
            f"Platform collision at {speed} m/s against 10 N/mm (paper Fig. 8a, 10a, 11a)",
            start,
            goal,
            speed,
            1.0 + 0.25 / speed,
            {
                "kind": "collision",
                "body": "platform",
                "at": round(fraction_before_goal(start, goal, speed, 0.04 if speed < 0.3 else 0.06), 3),
                "region": "hand_fingers",
                **PAPER_FIXTURE,
            },
            {"strategy": "retraction"},
        )
    for speed in (1.0, 1.5):
        # a person's lower arm (ISO/TS 15066: 40 N/mm, 2 kg, held by the arm) met by the platform
        # at full speed in the middle of a 0.4 m motion; the task expects the lower arm, so its speed
        # is capped at the permitted speed of ISO/TS 15066 A.3.2 (motion.body_region)
        start, goal = np.array([0, -0.20, 0.0]), np.array([0, 0.20, 0.0])
        write(
            f"lower_arm_collision_{speed}",
            f"Platform collision with a held lower arm (ISO/TS 15066) at {speed} m/s, every robot point's "
            "speed limited for the lower arm (ISO/TS 15066 A.3.2)",
            start,
            goal,
            speed,
            1.2,
            {
                "kind": "collision",
                "body": "platform",
                "at": round(fraction_before_goal(start, goal, speed, 0.2), 3),
                "region": "lower_arm_wrist",
            },
            {"strategy": "retraction"},
            motion={"body_region": "lower_arm_wrist"},
        )
    for chain in (1, 2, 3):
        for link in (1, 2):
            s = 0.6 if link == 1 else 0.5
            goal = link_motion(chain, link, s, 0.4)
            write(
                f"link{link}_collision_chain{chain}_0.4",
                f"Collision of link {link} of chain {chain} at s={s}, platform at 0.4 m/s (paper Fig. 10b/c, 11b/c)",
                HOME,
                goal,
                0.4,
                1.2,
                {
                    "kind": "collision",
                    "body": "link",
                    "chain": chain,
                    "link": link,
                    "s": s,
                    "at": 0.5,
                    "region": "lower_arm_wrist",
                    **PAPER_FIXTURE,
                },
                {"strategy": "retraction"},
            )
        for speed, duration in ((0.05, 4.0), (0.4, 2.0)):
            goal = elbow_closing_goal(robot, HOME, chain, 0.12)
            # the person's arm as a range: the default 1 N/mm arm is the optimistic end; 5 and 20 N/mm
            # arms and the fixed mount (a hand braced against something) squeeze harder
            for suffix, mount, what in ARMS:
                write(
                    f"clamping_chain{chain}_{speed}{suffix}",
                    f"Clamping of {what} (ISO/TS 15066) in the elbow of chain {chain} at {speed} m/s"
                    + (" (paper Fig. 8b, 10d, 11d with mount = 'fixed')" if not suffix else ""),
                    HOME,
                    goal,
                    speed,
                    duration,
                    {"kind": "clamping", "chain": chain, "at": 0.3, "region": "hand_fingers", **mount},
                    {"strategy": "auto"},
                )


def main(argv: list[str]) -> int:
    author()
    shipped = {f.name: f.read_text() for f in OUT.glob("*.toml")}
    if "--check" in argv:
        stale = sorted(n for n in LIBRARY.keys() | shipped.keys() if LIBRARY.get(n) != shipped.get(n))
        if stale:
            print(f"{OUT}: not what python scripts/make_scenarios.py authors: {', '.join(stale)}", file=sys.stderr)
            return 1
        return 0
    for name in shipped.keys() - LIBRARY.keys():
        (OUT / name).unlink()
    for name, text in LIBRARY.items():
        (OUT / name).write_text(text)
        print("wrote", name)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
