"""The report as a plain-text table (what ``arm-async bench`` prints)."""

from __future__ import annotations

from typing import Any

from .runner import FIGURES

__all__ = ("table",)


def table(report: dict[str, Any]) -> str:
    """The report as a plain-text table."""
    rows = [f"arm-async bench on {report['machine']}" + ("  (--quick: rough figures)" if report["quick"] else "")]

    def add(figure: str, name: str, value: Any, goal: str = "") -> None:
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        rows.append(f"  {figure:<16} {name:<38} {text:>12}  {goal}")

    if "overhead" in report:
        o = report["overhead"]
        goals = {"camera_off": "goal >= 0.85", "camera_on": "goal >= 1.0 (renders serially)",
                 "ur5e_camera_off": "goal >= 0.85"}
        for label, goal in goals.items():
            if label in o:
                add("1 overhead" if label == "camera_off" else "", f"{label}: bare loop RTF", o[label]["bare_rtf"])
                add("", f"{label}: arm_async RTF", o[label]["arm_async_rtf"])
                add("", f"{label}: ratio", o[label]["ratio"], goal)
    if "realtime" in report:
        r = report["realtime"]
        add("2 realtime", "achieved real-time factor", r["rtf"], "goal 1.00 ± 0.01")
        add("", "tick lateness p50 [ms]", r["lateness_p50_ms"])
        add("", "tick lateness p99 [ms]", r["lateness_p99_ms"])
        add("", "tick lateness max [ms]", r["lateness_max_ms"])
        add("", "frames late / skipped", f"{r.get('frames_late', 0)} / {r.get('frames_skipped', 0)}")
        off = r["camera_off_lateness"]
        add("", "camera off: lateness p99 [ms]", off["p99_ms"])
        base = r["bare_timer_lateness"]
        add("", "bare sleep loop lateness p99 [ms]", base["p99_ms"])
        add("", "camera on p99 - bare sleep p99 [ms]", r["camera_minus_bare_p99_ms"], "goal <= 1 ms")
    if "camera_designs" in report:
        cd = report["camera_designs"]
        for kind in ("process", "thread"):
            if kind in cd:
                add("2b render worker" if kind == "process" else "", f"{kind}: realtime p99 - bare p99 [ms]",
                    cd[kind]["minus_bare_p99_ms"])
                add("", f"{kind}: fast camera-on ratio", cd[kind]["fast_ratio"])
    if "subscribers" in report:
        sb = report["subscribers"]
        for label in ("camera_on", "camera_off"):
            if label in sb:
                add("2c subscribers" if label == "camera_on" else "", f"{label}: RTF, 100+100 / none",
                    sb[label]["ratio"],
                    "goal >= 0.9" if label == "camera_on" else "")
    if "arms" in report:
        a = report["arms"]
        add("2c arms", "one arm RTF", a["one_rtf"])
        for k in (2, 8):
            add("", f"{k} arms: RTF each / (one / {k})", a[f"{k}_arms"]["ratio"], "goal >= 0.9" if k == 8 else "")
    if "oracle_and_clock" in report:
        oc = report["oracle_and_clock"]
        add("2d oracle", "safety monitor µs per tick", oc["oracle_us_per_tick"])
        add("", "a tick without it [µs]", oc["tick_us_without"])
        for backend in ("asyncio", "trio"):
            add("", f"settle on {backend}, woken / idle [µs]",
                f"{oc[f'settle_{backend}_woken_us']:.3g} / {oc[f'settle_{backend}_idle_us']:.3g}")
    if "time_optimality" in report:
        t = report["time_optimality"]
        add("3 optimality", "time_elapsed / optimal (median)", t["ratio_median"])
        add("", "time_elapsed / optimal (max)", t["ratio_max"], "goal <= 1.05")
        add("", "max tracking error [rad]", t["max_tracking_error_rad"], "goal <= 0.01")
    if "cancel_latency" in report:
        c = report["cancel_latency"]
        add("4 cancel", "ticks cancel() -> brake (max)", c["ticks_to_brake_max"], "goal <= 1")
        add("", "brake duration / optimum (max)", c["brake_over_optimum_max"])
        add("", "cancel() -> CANCELED [s]", c["canceled_after_s_median"])
    if "per_goal" in report:
        g = report["per_goal"]
        add("5 per goal", "wall µs per short goal", g["wall_us_per_goal"])
        add("", f"RSS growth over {g['goals_soaked']} goals [MB]", g["rss_growth_mb"], "goal < 5 MB")
    if "lesson_vs_ours" in report:
        lv = report["lesson_vs_ours"]
        for key in ("time_to_goal_s", "at_goal_0_05_s", "peak_velocity_rad_s", "peak_jerk_rad_s3", "overshoot_rad",
                    "final_error_rad", "peak_effort_nm"):
            add("6 lesson vs us" if key == "time_to_goal_s" else "", f"{key}: lesson", lv["lesson"][key])
            add("", f"{key}: arm_async", lv["arm_async"][key])
    if "render" in report:
        rc = report["render"]
        for key, value in rc.items():
            if key.endswith("_ms"):
                add("7 render" if key.startswith("320") else "", f"{key[:-3]} per frame [ms]", value)
    if "planning" in report:
        p = report["planning"]
        for dofs in (2, 6, 7):
            q = p[f"{dofs}_joints"]
            add("8 planning" if dofs == 2 else "", f"{dofs} joints: µs per tick along a plan", q["step_us"])
            add("", f"{dofs} joints: µs per retargeting tick", q["retarget_tick_us"])
            add("", f"{dofs} joints: µs per streaming tick", q["stream_tick_us"])
            add("", f"{dofs} joints: µs per full plan", q["plan_us"])
    if "remote" in report:
        rm = report.get("remote", {})
        if rm.get("skipped"):
            add("9 remote", "skipped", "eclipse-zenoh not installed")
        elif rm:
            from ..remote.bench import rows as remote_rows

            for i, (name, value, goal) in enumerate(remote_rows(rm)):
                add("9 remote" if i == 0 else "", name, value, goal)
    if "viz" in report:
        v = report["viz"]
        if v.get("skipped"):
            add("10 live view", "skipped (the viz extra is missing)", "")
        else:
            first = True
            for case, f in v["realtime"].items():
                add("10 live view" if first else "", case, f"{f['lateness_p50_ms']:.3g} / {f['lateness_p99_ms']:.3g}",
                    "lateness p50 / p99 [ms]")
                first = False
            for case, rtf in v["fast_rtf"].items():
                add("", f"fast {case}", rtf, "real-time factor")
    if "rule8" in report:
        r8 = report["rule8"]
        first = True
        for scene in ("simple_arm", "ur5e"):
            f = r8.get(scene, {})
            if "goal_ms_median" not in f:
                continue
            add("11 rule 8" if first else "", f"{scene}: check per goal [ms] (median)", f["goal_ms_median"],
                "goal <= 2 ms" if scene == "ur5e" else "")
            add("", f"{scene}: check per goal [ms] (max)", f["goal_ms_max"])
            add("", f"{scene}: mover RTF with / without", f"{f['rtf_with_rule8']:.4g} / {f['rtf_without']:.4g}")
            add("", f"{scene}: mover RTF cost", f["rtf_cost"], "goal <= 0.10" if scene == "ur5e" else "")
            first = False
    rows.append("How each figure was measured:")
    for key in FIGURES:
        if key in report:
            rows.append(f"  {key}: {report[key]['how']}")
    return "\n".join(rows)
