#!/usr/bin/env python3
"""Peer test: pymavlink (the reference MAVLink implementation, with pyserial) as the flight
controller on one end of a socat pty pair, our tvp_link_mavlink_peer on the other.

* Every message we send is decoded by pymavlink and compared field by field with values this
  script computes itself from the same inputs (integers exactly, floats as float32 exactly,
  trigonometric results within 1 float32 ulp).
* The emulated FC sends ATTITUDE / GLOBAL_POSITION_INT / SYSTEM_TIME / HEARTBEAT stamped with
  its own boot clock and answers TIMESYNC like ArduPilot; our decoded values must be exact and
  our FC-clock offset estimate within 1 ms of the truth.

usage: pymavlink_peer.py PATH_TO_tvp_link_mavlink_peer
Exit 77 (CTest SKIP) if socat is missing.
"""
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time

os.environ["MAVLINK20"] = "1"
os.environ.setdefault("MAVLINK_DIALECT", "common")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def eq_f32(got, want, what):
    check(got == f32(want), f"{what}: got {got!r}, want float32({want!r}) = {f32(want)!r}")


def near_ulp(got, want, what):
    tol = abs(f32(want)) * 2.0 ** -23 + 1e-30
    check(abs(got - f32(want)) <= tol, f"{what}: got {got!r}, want {f32(want)!r} ±1 ulp")


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    peer = sys.argv[1]
    socat = shutil.which("socat")
    if socat is None:
        print("SKIPPED: socat not installed (Debian: apt-get install socat)")
        return 77

    tmp = tempfile.mkdtemp(prefix="tvp-mav-")
    ours, theirs = os.path.join(tmp, "ours"), os.path.join(tmp, "fc")
    socat_p = subprocess.Popen([socat, f"pty,raw,echo=0,link={ours}", f"pty,raw,echo=0,link={theirs}"])
    try:
        for _ in range(200):
            if os.path.exists(ours) and os.path.exists(theirs):
                break
            time.sleep(0.01)
        return run(peer, ours, theirs)
    finally:
        socat_p.terminate()
        socat_p.wait()
        shutil.rmtree(tmp, ignore_errors=True)


def run(peer, ours, theirs):
    # ---- inputs (the fix our side encodes) ------------------------------------------------
    fx = dict(t_ns=123_456_789_012, lat=47.3977419, lon=8.5455938, alt=535.25, north=3.5, east=-2.25,
              down=-42.0, yaw_deg=271.5, sigma_h=0.35, sigma_v=0.9, sigma_yaw_deg=1.5,
              utc_ns=1_797_154_215_250_000_000, roll_deg=4.0, pitch_deg=-3.0, att_yaw_deg=270.0,
              local_n=10.0, local_e=20.0, local_d=-41.5, olat=47.3977, olon=8.5456, oalt=520.0, sep=48.5)
    seconds = 3.0
    args = [peer, ours, str(seconds)] + [repr(fx[k]) if isinstance(fx[k], float) else str(fx[k]) for k in
                                         ["t_ns", "lat", "lon", "alt", "north", "east", "down", "yaw_deg",
                                          "sigma_h", "sigma_v", "sigma_yaw_deg", "utc_ns", "roll_deg",
                                          "pitch_deg", "att_yaw_deg", "local_n", "local_e", "local_d",
                                          "olat", "olon", "oalt", "sep"]]

    fc = mavutil.mavlink_connection(theirs, baud=115200, source_system=1, source_component=1,
                                    dialect="common")
    boot_mono_ns = time.monotonic_ns() - 1_234_567_891_000  # the FC booted 1234.57 s ago
    def fc_ns():
        return time.monotonic_ns() - boot_mono_ns

    proc = subprocess.Popen(args, stdout=subprocess.PIPE, text=True)
    received = {}
    sent_att = {}   # time_boot_ms -> (roll, pitch, yaw) as float32
    sent_height = {}
    our_timesync_replies = []
    t_end = time.monotonic() + seconds + 0.5
    next_att = next_pos = next_hb = next_ts = time.monotonic()
    k = 0
    while time.monotonic() < t_end and proc.poll() is None:
        now = time.monotonic()
        if now >= next_att:
            ms = fc_ns() // 1_000_000
            r, p, y = f32(0.01 * (k % 50)), f32(-0.02 * (k % 30)), f32(math.pi - 0.001 * k)
            if ms not in sent_att:
                sent_att[ms] = (r, p, y)
                fc.mav.attitude_send(ms, r, p, y, 0.0, 0.0, 0.0)
            k += 1
            next_att += 0.02
        if now >= next_pos:
            ms = fc_ns() // 1_000_000
            rel_mm = 40_000 + k
            if ms not in sent_height:
                sent_height[ms] = rel_mm
                fc.mav.global_position_int_send(ms, 473977419, 85455938, 560_000, rel_mm, 0, 0, 0, 65535)
            fc.mav.system_time_send(time.time_ns() // 1000, fc_ns() // 1_000_000)
            next_pos += 0.1
        if now >= next_hb:
            fc.mav.heartbeat_send(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, mav.MAV_STATE_ACTIVE)
            next_hb += 1.0
        if now >= next_ts:  # our own TIMESYNC request towards the companion, as PX4 does
            fc.mav.timesync_send(0, fc_ns())
            next_ts += 0.25
        while True:
            m = fc.recv_match(blocking=False)
            if m is None:
                break
            t = m.get_type()
            if t == "TIMESYNC":
                if m.tc1 == 0:  # answer like ArduPilot: tc1 = our boot time in ns, ts1 echoed
                    fc.mav.timesync_send(fc_ns(), m.ts1)
                else:
                    our_timesync_replies.append((m.tc1, time.monotonic_ns()))
                continue
            received.setdefault(t, []).append(m)
        time.sleep(0.001)

    out, _ = proc.communicate(timeout=10)
    check(proc.returncode == 0, f"peer exit code {proc.returncode}")
    events = [json.loads(line) for line in out.splitlines() if line.startswith("{")]

    # ---- what we sent, decoded by pymavlink ------------------------------------------------
    for t in ["HEARTBEAT", "GPS_INPUT", "VISION_POSITION_ESTIMATE", "LANDING_TARGET", "SET_GPS_GLOBAL_ORIGIN",
              "COMMAND_LONG"]:
        check(t in received, f"pymavlink received no {t}")
    if FAILURES:
        return 1
    for m in sum(received.values(), []):
        check(m.get_srcSystem() == 1 and m.get_srcComponent() == mav.MAV_COMP_ID_ONBOARD_COMPUTER,
              f"{m.get_type()} from {m.get_srcSystem()}/{m.get_srcComponent()}")
    check(fc.mav.total_receive_errors == 0, f"pymavlink receive errors {fc.mav.total_receive_errors}")
    check(all(m.get_msgbuf()[0] == 0xFD for m in sum(received.values(), [])), "all frames are MAVLink 2")

    hb = received["HEARTBEAT"][0]
    check(hb.type == mav.MAV_TYPE_ONBOARD_CONTROLLER and hb.autopilot == mav.MAV_AUTOPILOT_INVALID
          and hb.system_status == mav.MAV_STATE_ACTIVE and hb.mavlink_version == 3, f"HEARTBEAT {hb}")

    gps = received["GPS_INPUT"]
    north = [m for m in gps if m.fix_type == mav.GPS_FIX_TYPE_3D_FIX and m.yaw == 36000]
    check(north, "GPS_INPUT with a north heading sends yaw 36000")
    gps_ms = fx["utc_ns"] // 1_000_000 - 315_964_800_000 + 18_000
    lost = [m for m in gps if m.fix_type == mav.GPS_FIX_TYPE_NO_FIX]
    check(lost, "GPS_INPUT for an invalid fix has fix_type NO_FIX")
    for m in lost:  # no position, but still the GPS week and time of week
        check(m.lat == 0 and m.lon == 0 and m.yaw == 0 and m.satellites_visible == 0
              and m.time_week == gps_ms // 604_800_000 and m.time_week_ms == gps_ms % 604_800_000
              and m.ignore_flags & mav.GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY, f"invalid GPS_INPUT {m}")
    g = [m for m in gps if m.fix_type == mav.GPS_FIX_TYPE_3D_FIX and m.yaw != 36000][0]
    check(g.time_usec == fx["t_ns"] // 1000, f"GPS_INPUT.time_usec {g.time_usec}")
    check(g.gps_id == 0, "gps_id")
    check(g.ignore_flags == (mav.GPS_INPUT_IGNORE_FLAG_VEL_HORIZ | mav.GPS_INPUT_IGNORE_FLAG_VEL_VERT
                             | mav.GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY), f"ignore_flags {g.ignore_flags}")
    check(g.time_week == gps_ms // 604_800_000 and g.time_week_ms == gps_ms % 604_800_000,
          f"GPS week {g.time_week}/{g.time_week_ms}")
    check(g.fix_type == mav.GPS_FIX_TYPE_3D_FIX, "fix_type")
    check(g.lat == round(fx["lat"] * 1e7) and g.lon == round(fx["lon"] * 1e7), f"lat/lon {g.lat} {g.lon}")
    eq_f32(g.alt, fx["alt"] - fx["sep"], "GPS_INPUT.alt (MSL)")
    eq_f32(g.hdop, math.sqrt(2) * fx["sigma_h"] / 1.0, "hdop")
    eq_f32(g.vdop, fx["sigma_v"] / 1.0, "vdop")
    eq_f32(g.horiz_accuracy, fx["sigma_h"], "horiz_accuracy")
    eq_f32(g.vert_accuracy, fx["sigma_v"], "vert_accuracy")
    check(g.satellites_visible == 12, "satellites_visible")
    check(g.yaw == round(fx["yaw_deg"] * 100), f"yaw cdeg {g.yaw}")

    v = received["VISION_POSITION_ESTIMATE"][0]
    check(v.usec == fx["t_ns"] // 1000, "VPE.usec")
    eq_f32(v.x, fx["north"], "VPE.x")
    eq_f32(v.y, fx["east"], "VPE.y")
    eq_f32(v.z, fx["down"], "VPE.z")
    eq_f32(v.roll, 0.0, "VPE.roll")
    eq_f32(v.pitch, 0.0, "VPE.pitch")
    yaw_rad = fx["yaw_deg"] * math.pi / 180
    near_ulp(v.yaw, yaw_rad, "VPE.yaw")
    cov = [0.0] * 21
    cov[0] = cov[6] = fx["sigma_h"] ** 2
    cov[11] = fx["sigma_v"] ** 2
    cov[15] = cov[18] = 10.0
    cov[20] = (fx["sigma_yaw_deg"] * math.pi / 180) ** 2
    for i in range(21):
        near_ulp(v.covariance[i], cov[i], f"VPE.covariance[{i}]")

    lts = received["LANDING_TARGET"]
    body = [m for m in lts if m.frame == mav.MAV_FRAME_BODY_FRD]
    local = [m for m in lts if m.frame == mav.MAV_FRAME_LOCAL_NED]
    check(body and local, "LANDING_TARGET in both frames")
    if body and local:
        phi, th, psi = (fx[k] * math.pi / 180 for k in ["roll_deg", "pitch_deg", "att_yaw_deg"])
        cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(psi), math.sin(psi)
        # R_nb = Rz(psi) Ry(theta) Rx(phi); body = R_nb^T * (target - uav) in NED
        r = [[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
             [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
             [-st, ct * sf, ct * cf]]
        d = [-fx["north"], -fx["east"], -fx["down"]]
        b = [sum(r[row][col] * d[row] for row in range(3)) for col in range(3)]
        lt = body[0]
        check(lt.time_usec == fx["t_ns"] // 1000 and lt.position_valid == 1 and lt.target_num == 0
              and lt.type == mav.LANDING_TARGET_TYPE_VISION_FIDUCIAL, f"LANDING_TARGET body {lt}")
        near_ulp(lt.x, b[0], "LT.x")
        near_ulp(lt.y, b[1], "LT.y")
        near_ulp(lt.z, b[2], "LT.z")
        near_ulp(lt.distance, math.sqrt(sum(c * c for c in b)), "LT.distance")
        near_ulp(lt.angle_x, math.atan2(b[1], b[2]), "LT.angle_x")
        near_ulp(lt.angle_y, math.atan2(-b[0], b[2]), "LT.angle_y")
        check(list(lt.q) == [1.0, 0.0, 0.0, 0.0], "LT.q")
        # ArduPilot's companion backend rebuilds the line of sight from the angles:
        los = [-math.tan(lt.angle_y), math.tan(lt.angle_x), 1.0]
        n = math.sqrt(sum(c * c for c in los))
        for i in range(3):
            check(abs(los[i] / n - b[i] / math.sqrt(sum(c * c for c in b))) < 1e-6, "LT angles ↔ body vector")
        lp = local[0]
        eq_f32(lp.x, fx["local_n"] - fx["north"], "LT local x")
        eq_f32(lp.y, fx["local_e"] - fx["east"], "LT local y")
        eq_f32(lp.z, fx["local_d"] - fx["down"], "LT local z")
        check(lp.position_valid == 1, "LT local position_valid")

    o = received["SET_GPS_GLOBAL_ORIGIN"][0]
    check(o.target_system == 1 and o.latitude == round(fx["olat"] * 1e7) and o.longitude == round(fx["olon"] * 1e7)
          and o.altitude == round((fx["oalt"] - fx["sep"]) * 1000), f"SET_GPS_GLOBAL_ORIGIN {o}")
    c = received["COMMAND_LONG"][0]
    check(c.command == mav.MAV_CMD_SET_MESSAGE_INTERVAL and c.param1 == mav.MAVLINK_MSG_ID_ATTITUDE
          and c.param2 == 20000.0 and c.target_system == 1 and c.target_component == 1, f"COMMAND_LONG {c}")

    # our answers to the FC's TIMESYNC requests carry our CLOCK_MONOTONIC (= time.monotonic_ns)
    check(len(our_timesync_replies) > 5, f"{len(our_timesync_replies)} TIMESYNC replies")
    for tc1, rx in our_timesync_replies:
        check(0 <= rx - tc1 < 50_000_000, f"TIMESYNC reply tc1 {tc1} vs receive {rx}")

    # ---- what the FC sent, decoded by us ----------------------------------------------------
    summary = [e for e in events if e["event"] == "summary"]
    check(len(summary) == 1, "summary line")
    if not summary:
        return 1
    s = summary[0]
    err_ns = s["offset_ns"] - boot_mono_ns
    print(f"offset estimate error {err_ns / 1e6:+.3f} ms (bound ±{s['uncertainty_ns'] / 1e6:.3f} ms), "
          f"frames {s['frames']}, crc errors {s['crc_errors']}, sent {s['sent']}, dropped {s['dropped']}")
    check(s["round_trip_synced"], "TIMESYNC round trip synced")
    check(abs(err_ns) < 1_000_000, f"offset error {err_ns} ns ≥ 1 ms")
    check(s["crc_errors"] == 0, "crc errors")

    atts = [e for e in events if e["event"] == "attitude"]
    check(len(atts) > 50, f"{len(atts)} attitudes decoded")
    by_value = {v: ms for ms, v in sent_att.items()}  # yaw differs in every frame
    matched, worst = 0, 0
    for i, a in enumerate(atts):
        key = (f32(a["roll"]), f32(a["pitch"]), f32(a["yaw"]))
        if key not in by_value:
            check(False, f"attitude {a} was never sent")
            continue
        matched += 1
        # t_ns = FC stamp mapped with our estimate; the first ones (before the first
        # TIMESYNC reply) use the one-way bound, so check the second half
        if i >= len(atts) // 2:
            worst = max(worst, abs(a["t_ns"] - (by_value[key] * 1_000_000 + boot_mono_ns)))
    check(worst < 1_000_000, f"attitude time mapping error {worst} ns")
    heights = [e for e in events if e["event"] == "height"]
    check(len(heights) > 5, "heights decoded")
    sent_mm = set(sent_height.values())
    for h in heights:
        check(round(h["height_m"] * 1000) in sent_mm and abs(h["height_m"] * 1000 - round(h["height_m"] * 1000)) < 1e-6,
              f"height {h}")
    st = [e for e in events if e["event"] == "system_time"]
    check(len(st) > 5, "SYSTEM_TIME decoded")
    print(f"pymavlink decoded {sum(len(x) for x in received.values())} of our frames; we decoded "
          f"{matched} ATTITUDE, {len(heights)} heights, {len(st)} SYSTEM_TIME exactly")
    print(f"{'FAILED' if FAILURES else 'PASSED'}: {len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
