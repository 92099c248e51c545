// The bench's autopilot: a scripted PX4 on node-mavlink, on one end of a socat pty pair.
//
//   node peer.mjs --tty PATH --record FILE [--key-hex HEX] [--inject-unsigned N --inject-at-s S]
//
// Sends HEARTBEAT (1 Hz), LOCAL_POSITION_NED and ODOMETRY (30 Hz), EXTENDED_SYS_STATE (2 Hz) and
// HOME_POSITION (1 Hz) from a point-mass model that follows the setpoints in OFFBOARD; answers
// COMMAND_LONG the way PX4 does for arming, take-off, mode changes (OFFBOARD only while setpoints
// flow), land, RTL, message intervals and the camera. With --key-hex it signs what it sends and
// checks the signatures of what it receives. With --inject-unsigned N it sends N unsigned
// COMMAND_LONG (then one signed) to the companion, S seconds after it first hears it.
//
// Everything received is recorded, one JSON object per line, with a wall-clock timestamp (ms);
// lines are written with writeSync so that a SIGKILL loses nothing already received. The model's
// state is recorded at 5 Hz ("state" lines), in NED like the autopilot's own.
import fs from 'node:fs'
import tty from 'node:tty'
import { performance } from 'node:perf_hooks'
import {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature,
  minimal, common,
} from 'node-mavlink'

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1] && !all[i + 1].startsWith('--') ? all[i + 1] : 'true'])
  return acc
}, []))
if (!args.tty || !args.record) {
  console.error('usage: node peer.mjs --tty PATH --record FILE [--key-hex HEX] [--inject-unsigned N --inject-at-s S]')
  process.exit(2)
}

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY }
const SYSID = 1
const COMPID = 1 // MAV_COMP_ID_AUTOPILOT1
const COMPANION_COMPID = 191
const HOME_AMSL_M = 100.0 // reported in HOME_POSITION; NAV_TAKEOFF's altitude is AMSL on PX4
const DEFAULT_TAKEOFF_M = 2.5
const MAX_SPEED_XY = 3.0
const MAX_SPEED_Z = 1.5
const LAND_SPEED = 0.8
const VEL_TAU_S = 0.25
const OFFBOARD_LOSS_S = 0.5 // PX4's COM_OF_LOSS_T: no setpoint this long → leave OFFBOARD

// PX4 custom modes: main << 16 | sub << 24
const MAIN = { MANUAL: 1, POSCTL: 3, AUTO: 4, OFFBOARD: 6 }
const SUB = { TAKEOFF: 2, LOITER: 3, MISSION: 4, RTL: 5, LAND: 6 }
const RESULT = { ACCEPTED: 0, TEMPORARILY_REJECTED: 1, DENIED: 2, UNSUPPORTED: 3, FAILED: 4 }

const key = args['key-hex'] ? Buffer.from(args['key-hex'], 'hex') : null
const recordFd = fs.openSync(args.record, 'a')
const nowMs = () => performance.timeOrigin + performance.now()
function record(obj) {
  fs.writeSync(recordFd, JSON.stringify({ t_ms: Number(nowMs().toFixed(3)), ...obj }) + '\n')
}

// ---- the serial line ----
const fdIn = fs.openSync(args.tty, fs.constants.O_RDWR | fs.constants.O_NOCTTY)
const fdOut = fs.openSync(args.tty, fs.constants.O_RDWR | fs.constants.O_NOCTTY)
const input = new tty.ReadStream(fdIn)
input.setRawMode(true)
const output = new tty.WriteStream(fdOut)
const exitOnClose = () => process.exit(0)
input.on('error', exitOnClose)
output.on('error', exitOnClose)

let seq = 0
let signTicks = 0 // 10 µs ticks since 2015, strictly increasing
const protoPlain = new MavLinkProtocolV2(SYSID, COMPID)
const protoSigned = new MavLinkProtocolV2(SYSID, COMPID, MavLinkProtocolV2.IFLAG_SIGNED)
function sendMsg(msg, { sign = key !== null } = {}) {
  let buf
  if (sign) {
    const unsignedBuf = protoSigned.serialize(msg, seq)
    buf = Buffer.concat([unsignedBuf, Buffer.alloc(MavLinkPacketSignature.SIGNATURE_LENGTH)])
    const s = new MavLinkPacketSignature(buf)
    signTicks = Math.max(signTicks + 1, Math.floor((Date.now() - MavLinkProtocolV2.SIGNATURE_START_TIME) * 100))
    s.linkId = 0
    s.timestamp = signTicks
    s.signature = s.calculate(key)
  } else {
    buf = protoPlain.serialize(msg, seq)
  }
  seq = (seq + 1) & 255
  output.write(buf)
}

// ---- the vehicle model (NED) ----
const v = {
  armed: false, main: MAIN.AUTO, sub: SUB.LOITER,
  p: [0, 0, 0], vel: [0, 0, 0], yaw: 0,
  hold: [0, 0, 0], takeoffZ: -DEFAULT_TAKEOFF_M,
  rtlPhase: 0,
}
let setpoint = null // last SET_POSITION_TARGET_LOCAL_NED: {p, yaw, t}
const setpointTimes = [] // wall ms of recent setpoints, for the OFFBOARD rule
const customMode = () => (v.main << 16) | (v.sub << 24)
const onGround = () => v.p[2] > -0.05 && !v.armed
function setMode(main, sub = 0, why = '') {
  if (v.main === main && v.sub === sub) return
  v.main = main
  v.sub = sub
  if (main === MAIN.AUTO && sub === SUB.LOITER) v.hold = [...v.p]
  if (main === MAIN.AUTO && sub === SUB.RTL) v.rtlPhase = 0
  record({ kind: 'mode', main, sub, why })
}

function step(dt) {
  let target = null
  let descend = false
  if (v.armed) {
    if (v.main === MAIN.OFFBOARD) {
      if (!setpoint || nowMs() - setpoint.t > OFFBOARD_LOSS_S * 1000) {
        setMode(MAIN.AUTO, SUB.LOITER, 'offboard setpoints lost')
      } else {
        target = setpoint.p
        v.yaw = setpoint.yaw
      }
    }
    if (v.main === MAIN.AUTO) {
      if (v.sub === SUB.TAKEOFF) {
        target = [v.hold[0], v.hold[1], v.takeoffZ]
        if (Math.abs(v.p[2] - v.takeoffZ) < 0.1) setMode(MAIN.AUTO, SUB.LOITER, 'takeoff complete')
      } else if (v.sub === SUB.LOITER) {
        target = v.hold
      } else if (v.sub === SUB.RTL) {
        const d = Math.hypot(v.p[0], v.p[1])
        if (d > 0.2) target = [0, 0, v.p[2]]
        else descend = true
      } else if (v.sub === SUB.LAND) {
        descend = true
      }
    }
  }
  let cmd = [0, 0, 0]
  if (descend) {
    cmd = [0, 0, LAND_SPEED]
  } else if (target) {
    cmd = [0, 1, 2].map(i => 1.5 * (target[i] - v.p[i]))
    const h = Math.hypot(cmd[0], cmd[1])
    if (h > MAX_SPEED_XY) { cmd[0] *= MAX_SPEED_XY / h; cmd[1] *= MAX_SPEED_XY / h }
    cmd[2] = Math.max(-MAX_SPEED_Z, Math.min(MAX_SPEED_Z, cmd[2]))
  }
  const a = Math.min(1, dt / VEL_TAU_S)
  for (let i = 0; i < 3; i++) {
    v.vel[i] += (cmd[i] - v.vel[i]) * a
    v.p[i] += v.vel[i] * dt
  }
  if (v.p[2] >= 0) { // the ground
    v.p[2] = 0
    if (v.vel[2] > 0) v.vel[2] = 0
    if (v.armed && descend) {
      v.armed = false
      v.vel = [0, 0, 0]
      record({ kind: 'disarmed', why: 'landed' })
    }
  }
  if (!v.armed) { v.vel[0] = 0; v.vel[1] = 0 }
}

// ---- telemetry ----
const bootMs = nowMs()
const timeBootMs = () => Math.floor(nowMs() - bootMs)
function heartbeat() {
  const m = new minimal.Heartbeat()
  m.type = 2 // MAV_TYPE_QUADROTOR
  m.autopilot = 12 // MAV_AUTOPILOT_PX4
  m.baseMode = 1 | (v.armed ? 128 : 0)
  m.customMode = customMode()
  m.systemStatus = v.armed ? 4 : 3
  m.mavlinkVersion = 3
  sendMsg(m)
  record({ kind: 'tx_heartbeat', custom_mode: m.customMode, armed: v.armed })
  console.log(`peer: heartbeat ${nowMs().toFixed(1)}`)
}
function position() {
  const lp = new common.LocalPositionNed()
  lp.timeBootMs = timeBootMs()
  ;[lp.x, lp.y, lp.z] = v.p
  ;[lp.vx, lp.vy, lp.vz] = v.vel
  sendMsg(lp)
  const od = new common.Odometry()
  od.timeUsec = BigInt(Math.floor((nowMs() - bootMs) * 1000))
  od.frameId = 1 // MAV_FRAME_LOCAL_NED
  od.childFrameId = 12 // MAV_FRAME_BODY_FRD: velocity in the body frame, as PX4 sends it
  ;[od.x, od.y, od.z] = v.p
  od.q = [Math.cos(v.yaw / 2), 0, 0, Math.sin(v.yaw / 2)]
  const c = Math.cos(v.yaw), s = Math.sin(v.yaw)
  od.vx = c * v.vel[0] + s * v.vel[1]
  od.vy = -s * v.vel[0] + c * v.vel[1]
  od.vz = v.vel[2]
  od.rollspeed = 0; od.pitchspeed = 0; od.yawspeed = 0
  od.poseCovariance = new Array(21).fill(0)
  od.velocityCovariance = new Array(21).fill(0)
  od.resetCounter = 0
  od.estimatorType = 0
  od.quality = 100
  sendMsg(od)
}
function slowTelemetry(withHome) {
  const es = new common.ExtendedSysState()
  es.vtolState = 0
  es.landedState = onGround() ? 1 : (v.armed ? 2 : 1)
  sendMsg(es)
  if (withHome) {
    const h = new common.HomePosition()
    h.latitude = 473977420; h.longitude = 85455940; h.altitude = Math.round(HOME_AMSL_M * 1000)
    h.x = 0; h.y = 0; h.z = 0; h.q = [1, 0, 0, 0]
    h.approachX = 0; h.approachY = 0; h.approachZ = 0
    h.timeUsec = BigInt(0)
    sendMsg(h)
  }
}

// ---- commands ----
function ack(cmd, result, to) {
  const a = new common.CommandAck()
  a.command = cmd
  a.result = result
  a.progress = 0
  a.resultParam2 = 0
  a.targetSystem = to.sysid
  a.targetComponent = to.compid
  sendMsg(a)
}
function offboardStreamOk() {
  const t = nowMs()
  while (setpointTimes.length && t - setpointTimes[0] > 1000) setpointTimes.shift()
  return setpoint !== null && t - setpoint.t < OFFBOARD_LOSS_S * 1000 && setpointTimes.length > 2
}
function onCommand(c, from) {
  const p = [c._param1, c._param2, c._param3, c._param4, c._param5, c._param6, c._param7]
  let r = RESULT.UNSUPPORTED
  switch (c.command) {
    case 511: r = RESULT.ACCEPTED; break // SET_MESSAGE_INTERVAL (rates here are fixed)
    case 400: // ARM_DISARM
      if (p[0] === 1) {
        if (onGround() || v.armed) { v.armed = true; v.hold = [...v.p]; r = RESULT.ACCEPTED } else r = RESULT.DENIED
      } else {
        if (v.p[2] > -0.05) { v.armed = false; r = RESULT.ACCEPTED } else r = RESULT.DENIED
      }
      break
    case 22: // NAV_TAKEOFF: param7 AMSL, NaN = default height
      if (!v.armed) { r = RESULT.DENIED; break }
      v.takeoffZ = Number.isFinite(p[6]) ? -(p[6] - HOME_AMSL_M) : -DEFAULT_TAKEOFF_M
      v.hold = [...v.p]
      setMode(MAIN.AUTO, SUB.TAKEOFF, 'NAV_TAKEOFF')
      r = RESULT.ACCEPTED
      break
    case 176: { // DO_SET_MODE
      const main = Math.round(p[1]), sub = Math.round(p[2])
      if (main === MAIN.OFFBOARD) {
        const ok = offboardStreamOk()
        record({ kind: 'offboard_request', accepted: ok })
        if (!ok) { r = RESULT.DENIED; break }
      }
      setMode(main, sub, 'DO_SET_MODE')
      r = RESULT.ACCEPTED
      break
    }
    case 21: if (v.armed) { setMode(MAIN.AUTO, SUB.LAND, 'NAV_LAND'); r = RESULT.ACCEPTED } else r = RESULT.DENIED; break
    case 20: if (v.armed) { setMode(MAIN.AUTO, SUB.RTL, 'NAV_RETURN_TO_LAUNCH'); r = RESULT.ACCEPTED } else r = RESULT.DENIED; break
    case 2000: case 203: r = RESULT.ACCEPTED; break // camera
    default: r = RESULT.UNSUPPORTED
  }
  ack(c.command, r, from)
  return r
}

// ---- receive ----
let companionHeard = false
let injected = false
const reader = input.pipe(new MavLinkPacketSplitter()).pipe(new MavLinkPacketParser())
reader.on('data', packet => {
  const h = packet.header
  const clazz = REGISTRY[h.msgid]
  const signed = packet.signature !== null && packet.signature !== undefined
  const rec = { kind: 'rx', msgid: h.msgid, sysid: h.sysid, compid: h.compid, seq: h.seq, signed }
  if (signed && key) rec.sig_ok = packet.signature.matches(key)
  let data = null
  if (clazz) {
    data = packet.protocol.data(packet.payload, clazz)
    rec.name = clazz.MSG_NAME
  }
  if (h.msgid === 0 && data) {
    rec.type = data.type; rec.autopilot = data.autopilot; rec.system_status = data.systemStatus
    if (h.compid === COMPANION_COMPID) companionHeard = true
  } else if (h.msgid === 76 && data) {
    rec.command = data.command; rec.confirmation = data.confirmation
    rec.target = [data.targetSystem, data.targetComponent]
    rec.params = [data._param1, data._param2, data._param3, data._param4, data._param5, data._param6, data._param7]
  } else if (h.msgid === 77 && data) {
    rec.command = data.command; rec.result = data.result
  } else if (h.msgid === 84 && data) {
    rec.sp = [data.x, data.y, data.z]; rec.yaw = data.yaw; rec.type_mask = data.typeMask; rec.frame = data.coordinateFrame
  }
  record(rec)
  const authentic = !key || (signed && rec.sig_ok)
  if (!authentic || h.sysid !== SYSID) return
  if (h.msgid === 76 && data && data.targetSystem === SYSID && (data.targetComponent === COMPID || data.targetComponent === 0)) {
    const r = onCommand(data, { sysid: h.sysid, compid: h.compid })
    record({ kind: 'tx_ack', command: data.command, result: r, confirmation: data.confirmation })
  } else if (h.msgid === 84 && data) {
    setpoint = { p: [data.x, data.y, data.z], yaw: data.yaw, t: nowMs() }
    setpointTimes.push(setpoint.t)
  }
})

// ---- timers ----
let last = performance.now()
let ticks = 0
setInterval(() => {
  const t = performance.now()
  step(Math.min(0.1, (t - last) / 1000))
  last = t
  position()
  if (++ticks % 6 === 0) record({ kind: 'state', p: v.p.map(x => Number(x.toFixed(3))), armed: v.armed, custom_mode: customMode() })
  if (ticks % 15 === 0) slowTelemetry(ticks % 30 === 0)
}, 1000 / 30)
heartbeat()
setInterval(heartbeat, 1000)

const injectN = Number(args['inject-unsigned'] || 0)
const injectAtMs = Number(args['inject-at-s'] || 3) * 1000
if (injectN > 0) {
  let heardAt = null
  const timer = setInterval(() => {
    if (!companionHeard) return
    if (heardAt === null) heardAt = nowMs()
    if (injected || nowMs() - heardAt < injectAtMs) return
    injected = true
    clearInterval(timer)
    const mk = () => {
      const c = new common.CommandLong()
      c.targetSystem = SYSID
      c.targetComponent = COMPANION_COMPID
      c.command = 512 // MAV_CMD_REQUEST_MESSAGE: something a companion might be asked
      c.confirmation = 0
      c._param1 = 0; c._param2 = 0; c._param3 = 0; c._param4 = 0; c._param5 = 0; c._param6 = 0; c._param7 = 0
      return c
    }
    for (let i = 0; i < injectN; i++) {
      sendMsg(mk(), { sign: false })
      record({ kind: 'tx_injected', signed: false })
    }
    if (key) {
      sendMsg(mk(), { sign: true })
      record({ kind: 'tx_injected', signed: true })
    }
  }, 50)
}

const stop = () => { record({ kind: 'exit' }); process.exit(0) }
process.on('SIGTERM', stop)
process.on('SIGINT', stop)
record({ kind: 'start', tty: args.tty, signing: key !== null })
console.log('peer: started')
