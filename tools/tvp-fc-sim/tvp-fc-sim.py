#!/usr/bin/env python3
"""tvp-fc-sim: a flight controller on a serial line, for a bench without an FC and for the
daemon's end-to-end tests (src/daemon/README.md, "Bench").

It speaks MAVLink 2 (pymavlink, the reference implementation) like ArduPilot or PX4 towards
tvpd's telemetry port:
  * HEARTBEAT at 1 Hz; COMMAND_ACK for every SET_MESSAGE_INTERVAL, and a stream starts only
    once tvpd asks for it (as with an FC whose stream rates are 0), unless --default-streams;
  * ATTITUDE, ALTITUDE (PX4) or GLOBAL_POSITION_INT (ArduPilot) and SYSTEM_TIME played from
    a recording's telemetry.csv in real time (--recording), or a level hover (--hover-m);
  * TIMESYNC answered like ArduPilot (tc1 = its clock, ts1 echoed); --px4 also sends its own
    requests as PX4 does;
  * its clock ("time since boot") is the recording's clock, so that tvpd with the same
    recording as its file source and [daemon] file_clock = "fc" meets every frame's own
    telemetry; SYSTEM_TIME carries the recording's UTC (frames.csv utc_ns) or the host's;
  * faults: --gap START_S,DURATION_S (no telemetry for a while), --reboot-at S (the FC
    restarts: its clock starts again from 0);
  * --log FILE: what tvpd sends, decoded, one JSON object per line (GPS_INPUT, STATUSTEXT,
    HEARTBEAT, COMMAND_LONG, SET_GPS_GLOBAL_ORIGIN, VISION_POSITION_ESTIMATE,
    LANDING_TARGET); --raw FILE: every byte received, for the FC parser oracles.

usage: tvp-fc-sim.py --port DEVICE [--baud 921600] [--recording DIR | --hover-m H]
                     [--duration-s S] [--autopilot ardupilot|px4] [--loop] ...
Stops at the end of the recording (unless --loop), after --duration-s, or on SIGTERM/SIGINT.
"""
import argparse
import csv
import json
import math
import os
import signal
import sys
import time

os.environ["MAVLINK20"] = "1"
os.environ.setdefault("MAVLINK_DIALECT", "common")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

STOP = False


def on_signal(_sig, _frame):
    global STOP
    STOP = True


def read_telemetry(rec):
    """(t_ns, roll, pitch, yaw rad or None, baro m or None) rows of telemetry.csv."""
    rows = []
    with open(os.path.join(rec, "telemetry.csv"), newline="") as f:
        for r in csv.DictReader(f):
            t = int(r["t_ns"])
            att = None
            if r["roll_deg"] != "":
                att = tuple(math.radians(float(r[k])) for k in ("roll_deg", "pitch_deg", "yaw_deg"))
            h = float(r["baro_alt_m"]) if r["baro_alt_m"] != "" else None
            rows.append((t, att, h))
    return rows


def recording_utc(rec):
    """(t_ns, utc_ns) of the recording's first frame with a UTC, or None."""
    try:
        with open(os.path.join(rec, "frames.csv"), newline="") as f:
            for r in csv.DictReader(f):
                if r.get("utc_ns"):
                    return int(r["t_ns"]), int(r["utc_ns"])
    except OSError:
        pass
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", required=True, help="serial device (a pty's path, /dev/ttyUSB0, ...)")
    ap.add_argument("--baud", type=int, default=921600)
    ap.add_argument("--recording", help="recording directory: its telemetry.csv is played")
    ap.add_argument("--hover-m", type=float, help="without a recording: a level hover at this height, m")
    ap.add_argument("--yaw-deg", type=float, default=0.0, help="hover heading, deg")
    ap.add_argument("--duration-s", type=float, default=0.0, help="stop after this long (0 = end of the recording)")
    ap.add_argument("--loop", action="store_true", help="play the recording again and again")
    ap.add_argument("--autopilot", choices=["ardupilot", "px4"], default="ardupilot")
    ap.add_argument("--height-message", choices=["auto", "altitude", "global_position_int"], default="auto",
                    help="auto: GLOBAL_POSITION_INT for ardupilot, ALTITUDE for px4")
    ap.add_argument("--default-streams", action="store_true", help="stream without being asked")
    ap.add_argument("--px4", action="store_true", help="also send TIMESYNC requests (PX4 does)")
    ap.add_argument("--gap", action="append", default=[], help="START_S,DURATION_S: no telemetry then")
    ap.add_argument("--reboot-at", type=float, action="append", default=[], help="restart the FC clock at S")
    ap.add_argument("--start-delay-s", type=float, default=0.0, help="wait before playing (heartbeat meanwhile)")
    ap.add_argument("--log", help="JSON lines of what tvpd sends")
    ap.add_argument("--raw", help="every byte received from tvpd")
    ap.add_argument("--system-id", type=int, default=1)
    a = ap.parse_args()
    if not a.recording and a.hover_m is None:
        ap.error("give --recording DIR or --hover-m H")

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    rows = read_telemetry(a.recording) if a.recording else []
    if a.recording and not rows:
        print(f"tvp-fc-sim: {a.recording}/telemetry.csv has no samples", file=sys.stderr)
        return 1
    utc_ref = recording_utc(a.recording) if a.recording else None
    gaps = [tuple(float(x) for x in g.split(",")) for g in a.gap]
    height_msg = a.height_message
    if height_msg == "auto":
        height_msg = "altitude" if a.autopilot == "px4" else "global_position_int"
    autopilot = mav.MAV_AUTOPILOT_PX4 if a.autopilot == "px4" else mav.MAV_AUTOPILOT_ARDUPILOTMEGA

    fc = mavutil.mavlink_connection(a.port, baud=a.baud, source_system=a.system_id, source_component=1,
                                    dialect="common")
    log = open(a.log, "w", buffering=1) if a.log else None
    raw = open(a.raw, "wb") if a.raw else None
    if raw:  # every byte pymavlink reads, before parsing
        port_read = fc.port.read

        def tee(n=1):
            b = port_read(n)
            raw.write(b)
            return b
        fc.port.read = tee

    # The FC's clock: the recording's, t_fc = t0 + (now - start); after a reboot from 0.
    start = time.monotonic_ns() + int(a.start_delay_s * 1e9)
    t0 = rows[0][0] if rows else 0
    boot_shift = 0  # subtracted from the FC clock after --reboot-at
    reboots = sorted(a.reboot_at)

    def fc_ns(now):
        return t0 + (now - start) - boot_shift

    enabled = set()  # message ids tvpd asked for
    if a.default_streams:
        enabled = {mav.MAVLINK_MSG_ID_ATTITUDE, mav.MAVLINK_MSG_ID_ALTITUDE, mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                   mav.MAVLINK_MSG_ID_SYSTEM_TIME, mav.MAVLINK_MSG_ID_SCALED_PRESSURE}
    next_row = 0
    next_hb = next_systime = next_ts = next_hover = time.monotonic_ns()
    counts = {"attitude": 0, "height": 0, "requests": 0, "timesync_answers": 0}
    played_until = 0
    while not STOP:
        now = time.monotonic_ns()
        if a.duration_s > 0 and now - start > a.duration_s * 1e9:
            break
        elapsed_s = (now - start) / 1e9
        if reboots and elapsed_s >= reboots[0]:
            boot_shift = fc_ns(now) - 0  # the clock starts again from 0
            reboots.pop(0)
            if log:
                log.write(json.dumps({"event": "reboot", "at_s": elapsed_s}) + "\n")
        in_gap = any(g0 <= elapsed_s < g0 + gd for g0, gd in gaps)
        if now >= next_hb:
            fc.mav.heartbeat_send(mav.MAV_TYPE_QUADROTOR, autopilot, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0,
                                  mav.MAV_STATE_ACTIVE)
            next_hb += 1_000_000_000
        if now >= start:
            t_fc = fc_ns(now)
            if rows:
                # Play every sample whose (recording) time has come, stamped with the FC clock.
                while next_row < len(rows) and rows[next_row][0] - t0 <= now - start:
                    t, att, h = rows[next_row]
                    next_row += 1
                    played_until = t
                    if in_gap:
                        continue
                    ms = max(0, (t - boot_shift)) // 1_000_000
                    if att is not None and mav.MAVLINK_MSG_ID_ATTITUDE in enabled:
                        fc.mav.attitude_send(ms, att[0], att[1], att[2], 0.0, 0.0, 0.0)
                        counts["attitude"] += 1
                    if h is not None:
                        if height_msg == "altitude" and mav.MAVLINK_MSG_ID_ALTITUDE in enabled:
                            fc.mav.altitude_send(max(0, t - boot_shift) // 1000, h, h, h, h, h, -1.0)
                            counts["height"] += 1
                        elif height_msg == "global_position_int" and mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT in enabled:
                            fc.mav.global_position_int_send(ms, 0, 0, int(h * 1000), int(round(h * 1000)), 0, 0, 0,
                                                            65535)
                            counts["height"] += 1
                    if h is not None and mav.MAVLINK_MSG_ID_SCALED_PRESSURE in enabled:
                        # The standard atmosphere at the height above a sea-level take-off point.
                        press = 1013.25 * (1.0 - 2.25577e-5 * h) ** 5.25588
                        fc.mav.scaled_pressure_send(ms, press, 0.0, 1500)
                if next_row >= len(rows):
                    if a.loop:
                        next_row = 0
                        start = now
                        t0 = rows[0][0]
                    elif a.duration_s <= 0:
                        break
            elif now >= next_hover and not in_gap:  # a level hover at 50 Hz attitude, 10 Hz height
                ms = max(0, t_fc) // 1_000_000
                if mav.MAVLINK_MSG_ID_ATTITUDE in enabled:
                    fc.mav.attitude_send(ms, 0.0, 0.0, math.radians(a.yaw_deg), 0.0, 0.0, 0.0)
                    counts["attitude"] += 1
                if counts["attitude"] % 5 == 0:
                    if height_msg == "altitude" and mav.MAVLINK_MSG_ID_ALTITUDE in enabled:
                        fc.mav.altitude_send(max(0, t_fc) // 1000, a.hover_m, a.hover_m, a.hover_m, a.hover_m,
                                             a.hover_m, -1.0)
                    elif mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT in enabled:
                        fc.mav.global_position_int_send(ms, 0, 0, int(a.hover_m * 1000), int(a.hover_m * 1000), 0, 0,
                                                        0, 65535)
                    counts["height"] += 1
                next_hover += 20_000_000
            if now >= next_systime and mav.MAVLINK_MSG_ID_SYSTEM_TIME in enabled and not in_gap:
                # UTC of "now" on the FC: the recording's, moved on with the FC clock, else the host's.
                t_rec = t0 + (now - start)
                utc_ns = utc_ref[1] + (t_rec - utc_ref[0]) if utc_ref else time.time_ns()
                fc.mav.system_time_send(utc_ns // 1000, max(0, t_fc) // 1_000_000)
                next_systime += 1_000_000_000
            if a.px4 and now >= next_ts:
                fc.mav.timesync_send(0, max(0, t_fc))
                next_ts += 500_000_000
        while True:
            m = fc.recv_match(blocking=False)
            if m is None:
                break
            t = m.get_type()
            rx = time.monotonic_ns()
            if t == "TIMESYNC":
                if m.tc1 == 0:  # a request: answer like ArduPilot (tc1 = our clock in ns, ts1 echoed)
                    fc.mav.timesync_send(max(0, fc_ns(rx)), m.ts1)
                    counts["timesync_answers"] += 1
                continue
            if t == "COMMAND_LONG" and m.command == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
                counts["requests"] += 1
                msg_id = int(m.param1)
                if m.param2 > 0:
                    enabled.add(msg_id)
                else:
                    enabled.discard(msg_id)
                fc.mav.command_ack_send(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAV_RESULT_ACCEPTED)
            if log:
                e = {"event": t, "rx_ns": rx}
                if t == "GPS_INPUT":
                    e.update(time_usec=m.time_usec, fix_type=m.fix_type, lat=m.lat, lon=m.lon, alt=m.alt, hdop=m.hdop,
                             yaw=m.yaw, time_week=m.time_week, time_week_ms=m.time_week_ms,
                             horiz_accuracy=m.horiz_accuracy)
                elif t == "STATUSTEXT":
                    e.update(severity=m.severity, text=m.text)
                elif t == "COMMAND_LONG":
                    e.update(command=m.command, param1=m.param1, param2=m.param2)
                elif t == "HEARTBEAT":
                    e.update(system_status=m.system_status, type=m.type)
                elif t == "VISION_POSITION_ESTIMATE":
                    e.update(usec=m.usec, x=m.x, y=m.y, z=m.z)
                elif t == "LANDING_TARGET":
                    e.update(time_usec=m.time_usec, frame=m.frame, x=m.x, y=m.y, z=m.z)
                log.write(json.dumps(e) + "\n")
        time.sleep(0.0005)
    summary = dict(counts, played_until_ns=played_until, receive_errors=fc.mav.total_receive_errors)
    print("tvp-fc-sim: " + json.dumps(summary), file=sys.stderr)
    if log:
        log.write(json.dumps(dict(summary, event="summary")) + "\n")
        log.close()
    if raw:
        raw.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
