// The serial-loopback bench (ctest: mavlink_bench). socat makes a pty pair; peer.mjs plays PX4 on
// one end, the real gatsbi flight binary flies bench.toml's 3-waypoint mission on the other, with
// MAVLink signing on. Then the peer is killed (the link must be declared lost within 1.5 s and
// logged) and restarted (the link must resume). Asserts, from the peer's record and gatsbi's
// stdout and flight log:
//   - gatsbi's HEARTBEAT: 1 Hz ± 10 %, MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, comp 191;
//   - OFFBOARD requested only after the setpoints had streamed for about a second;
//   - setpoints at ≥ 10 Hz with no gap over 200 ms while streaming; every waypoint reached
//     (gatsbi says so, and the peer's own model passed within tolerance of each, in NED);
//   - every frame from gatsbi signed and authentic; unsigned COMMAND_LONG sent to gatsbi rejected
//     (no answer) and counted, a signed one answered;
//   - peer killed → "link: lost" within 1.5 s, in stdout and in the flight log; peer restarted →
//     "link: regained" and gatsbi's heartbeats reach the new peer.
//
//   node run_bench.mjs --host-gatsbi PATH [--flight-gatsbi PATH] [--gatsbi-log PATH] --out DIR
import { spawn, spawnSync } from 'node:child_process'
import fs from 'node:fs'
import path from 'node:path'
import crypto from 'node:crypto'
import readline from 'node:readline'
import { fileURLToPath } from 'node:url'

const here = path.dirname(fileURLToPath(import.meta.url))
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]])
  return acc
}, []))

const INJECT_UNSIGNED = 3
const MISSION_TIMEOUT_MS = 90_000
const LOSS_LIMIT_MS = 1500
const failures = []
const notes = []
const check = (ok, what) => { (ok ? notes : failures).push((ok ? 'ok   ' : 'FAIL ') + what); return ok }
const sleep = ms => new Promise(r => setTimeout(r, ms))
const now = () => performance.timeOrigin + performance.now()

function die(msg) {
  console.error(`bench: ${msg}`)
  console.log('0 passed, 1 failed')
  process.exit(1)
}

if (!fs.existsSync(path.join(here, 'node_modules', 'node-mavlink'))) {
  die('test/bench/node_modules is missing: run ./toolchain/bootstrap (it does `npm ci` there)')
}
if (spawnSync('socat', ['-V']).status !== 0) die('socat is not installed: run ./toolchain/bootstrap')

const out = path.resolve(args.out || path.join(here, 'run'))
fs.rmSync(out, { recursive: true, force: true })
fs.mkdirSync(out, { recursive: true })

// ---- the binary: the flight build's when it exists and matches this source, else the host's ----
function pickBinary() {
  const cfg = path.join(here, 'bench.toml')
  for (let [name, bin] of [['flight', args['flight-gatsbi']], ['host', args['host-gatsbi']]]) {
    if (!bin || !fs.existsSync(bin)) continue
    bin = path.resolve(bin)
    const r = spawnSync(bin, ['--check-config', cfg], { encoding: 'utf8' })
    if (r.status === 0) return { name, bin }
    console.log(`bench: ${name} binary ${bin} does not accept bench.toml (stale build?): ${(r.stderr || '').trim()}`)
  }
  die('no gatsbi binary that accepts test/bench/bench.toml')
}
const gatsbiBin = pickBinary()
console.log(`bench: gatsbi = ${gatsbiBin.bin} (${gatsbiBin.name} build)`)

// ---- configuration: bench.toml with signing on and absolute paths ----
const keyHex = crypto.randomBytes(32).toString('hex')
const keyFile = path.join(out, 'signing.key')
fs.writeFileSync(keyFile, keyHex + '\n', { mode: 0o600 })
fs.chmodSync(keyFile, 0o600)
let toml = fs.readFileSync(path.join(here, 'bench.toml'), 'utf8')
toml = toml
  .replace(/^schedule_file = .*$/m, `schedule_file = "${path.resolve(here, '../../config/schedule.toml')}"`)
  .replace(/^signing = .*$/m, 'signing = true')
  .replace(/^signing_key_file = .*$/m, `signing_key_file = "${keyFile}"`)
const cfgFile = path.join(out, 'bench.toml')
fs.writeFileSync(cfgFile, toml)

// ---- processes ----
const children = new Set()
function start(cmd, argv, name, onLine) {
  const p = spawn(cmd, argv, { cwd: out, stdio: ['ignore', 'pipe', 'pipe'] })
  children.add(p)
  const log = fs.createWriteStream(path.join(out, `${name}.out`))
  for (const s of [p.stdout, p.stderr]) {
    readline.createInterface({ input: s }).on('line', line => {
      const t = now()
      log.write(`${t.toFixed(1)} ${line}\n`)
      if (onLine) onLine(line, t)
    })
  }
  p.on('exit', (code, sig) => { children.delete(p); p.exitInfo = { code, sig, t: now() } })
  return p
}
function cleanup() {
  for (const p of children) { try { p.kill('SIGKILL') } catch { } }
}
process.on('exit', cleanup)
process.on('SIGINT', () => { cleanup(); process.exit(130) })

async function waitFor(cond, timeoutMs, what) {
  const t0 = now()
  while (now() - t0 < timeoutMs) {
    const v = cond()
    if (v) return v
    await sleep(20)
  }
  return check(false, `timed out after ${timeoutMs} ms waiting for ${what}`) && null
}

const gattyLink = path.join(out, 'gatsbi.tty')
const peerLink = path.join(out, 'peer.tty')
async function startLine() {
  const s = start('socat', [`pty,raw,echo=0,link=${gattyLink}`, `pty,raw,echo=0,link=${peerLink}`], `socat-${Date.now()}`)
  await waitFor(() => fs.existsSync(gattyLink) && fs.existsSync(peerLink), 5000, 'socat ptys')
  return s
}
let peerHeartbeats = []
function startPeer(n, extra = []) {
  peerHeartbeats = []
  return start('node', [path.join(here, 'peer.mjs'), '--tty', peerLink, '--record', path.join(out, `peer-${n}.ndjson`),
    '--key-hex', keyHex, ...extra], `peer-${n}`, (line, t) => { if (line.startsWith('peer: heartbeat')) peerHeartbeats.push(t) })
}

const gLines = [] // {t, line}
const findLine = re => gLines.find(l => re.test(l.line))

// ---- run ----
const t0 = now()
let socat = await startLine()
let peer = startPeer(1, ['--inject-unsigned', String(INJECT_UNSIGNED), '--inject-at-s', '3'])
await sleep(300)
const gatsbi = start(gatsbiBin.bin, ['--config', cfgFile], 'gatsbi', (line, t) => gLines.push({ t, line }))

const done = await waitFor(() => findLine(/mission: (complete|aborted)/) || (gatsbi.exitInfo && { line: 'exited' }),
  MISSION_TIMEOUT_MS, 'the mission to finish')
check(done && /complete/.test(done.line), `mission completed (${done ? done.line : 'no end'})`)
for (let k = 1; k <= 3; k++) check(findLine(new RegExp(`waypoint ${k} of 3 reached`)), `gatsbi reports waypoint ${k} of 3 reached`)

// Kill the peer half-way between two of its heartbeats (so the expected detection, ~1.0 s, sits
// well inside the 1.5 s bound whatever the timer jitter), then the line with it (an unplugged cable).
await sleep(1000)
const hbSeen = peerHeartbeats.length
await waitFor(() => peerHeartbeats.length > hbSeen, 3000, 'a peer heartbeat')
await sleep(500)
const tKill = now()
peer.kill('SIGKILL')
socat.kill('SIGTERM')
const lost = await waitFor(() => gLines.find(l => l.t >= tKill && /link: lost/.test(l.line)), 5000, 'link loss')
let lossMs = null
if (lost) {
  lossMs = lost.t - tKill
  check(lossMs <= LOSS_LIMIT_MS, `link loss detected ${lossMs.toFixed(0)} ms after the peer was killed (limit ${LOSS_LIMIT_MS} ms): ${lost.line}`)
}
check(!gatsbi.exitInfo, 'gatsbi still running with the line gone')

await sleep(1500) // gatsbi keeps retrying the missing device meanwhile
socat = await startLine()
peer = startPeer(2)
const regained = await waitFor(() => findLine(/link: regained/), 10000, 'link regained')
check(regained, `link resumed after the peer restarted${regained ? ` (${regained.line})` : ''}`)
await sleep(2500)

gatsbi.kill('SIGINT')
await waitFor(() => gatsbi.exitInfo, 10000, 'gatsbi to exit')
check(gatsbi.exitInfo && gatsbi.exitInfo.code === 0, `gatsbi exited cleanly (${JSON.stringify(gatsbi.exitInfo)})`)
peer.kill('SIGTERM')
socat.kill('SIGTERM')
await sleep(300)

// ---- the peer's record of the mission run ----
const load = f => fs.existsSync(f) ? fs.readFileSync(f, 'utf8').trim().split('\n').filter(Boolean).map(l => JSON.parse(l)) : []
const r1 = load(path.join(out, 'peer-1.ndjson'))
const r2 = load(path.join(out, 'peer-2.ndjson'))
const fromGatsbi = r => r.kind === 'rx' && r.sysid === 1 && r.compid === 191

const hbs = r1.filter(r => fromGatsbi(r) && r.msgid === 0)
check(hbs.length >= 10, `peer received ${hbs.length} heartbeats from gatsbi`)
check(hbs.every(r => r.type === 18 && r.autopilot === 8), 'heartbeats are MAV_TYPE_ONBOARD_CONTROLLER / MAV_AUTOPILOT_INVALID')
const hbT = hbs.map(r => r.t_ms)
const hbIv = hbT.slice(1).map((t, i) => t - hbT[i])
// The first interval includes start-up (the pty, the first frame); the rate is taken after it.
const steady = hbIv.slice(1)
const hbRate = (steady.length) / ((hbT.at(-1) - hbT[1]) / 1000)
check(Math.abs(hbRate - 1) <= 0.1, `heartbeat rate ${hbRate.toFixed(3)} Hz (1 Hz ± 10 %)`)
const hbWithin = steady.filter(iv => Math.abs(iv - 1000) <= 100).length
check(hbWithin >= 0.95 * steady.length, `${hbWithin} of ${steady.length} heartbeat intervals within 1 s ± 10 % (min ${Math.min(...steady).toFixed(0)} ms, max ${Math.max(...steady).toFixed(0)} ms)`)

const sps = r1.filter(r => fromGatsbi(r) && r.msgid === 84)
const spT = sps.map(r => r.t_ms)
const spGaps = spT.slice(1).map((t, i) => t - spT[i])
// Streaming runs from take-off until RTL; it is one stream (no restart) in this mission.
const spRate = (spT.length - 1) / ((spT.at(-1) - spT[0]) / 1000)
const maxGap = Math.max(...spGaps)
check(sps.length > 50 && spRate >= 10, `setpoint rate ${spRate.toFixed(2)} Hz over ${sps.length} setpoints (>= 10 Hz)`)
check(maxGap <= 200, `largest setpoint gap ${maxGap.toFixed(1)} ms (<= 200 ms)`)
check(sps.every(r => r.frame === 1), 'setpoints in MAV_FRAME_LOCAL_NED')

const modeCmds = r1.filter(r => fromGatsbi(r) && r.msgid === 76 && r.command === 176 && Math.round(r.params[1]) === 6)
if (check(modeCmds.length >= 1, `OFFBOARD requested (${modeCmds.length} request(s))`)) {
  const tReq = modeCmds[0].t_ms
  const before = spT.filter(t => t <= tReq)
  let streamStart = before.length ? before[0] : null
  for (let i = 1; i < before.length; i++) if (before[i] - before[i - 1] > 500) streamStart = before[i]
  const streamedMs = streamStart === null ? 0 : tReq - streamStart
  check(streamedMs >= 950, `OFFBOARD requested after ${streamedMs.toFixed(0)} ms of setpoint streaming (>= ~1 s)`)
  check(r1.some(r => r.kind === 'offboard_request' && r.accepted), 'peer accepted OFFBOARD')
}

// Waypoints as the peer's own model flew them (NED = north, east, down from ENU east, north, up).
const states = r1.filter(r => r.kind === 'state')
const wpsEnu = [[0, 0, 3], [4, 0, 3], [4, 4, 3]]
wpsEnu.forEach(([e, n, u], i) => {
  const best = Math.min(...states.map(s => Math.hypot(s.p[0] - n, s.p[1] - e, s.p[2] + u)))
  check(best <= 0.35, `peer's model passed within ${best.toFixed(2)} m of waypoint ${i + 1} (${n}, ${e}, ${-u}) NED`)
})
check(r1.some(r => r.kind === 'disarmed'), 'peer landed and disarmed after RTL')

const fromG = r1.filter(fromGatsbi)
const unsignedFromG = fromG.filter(r => !r.signed).length
const badSig = fromG.filter(r => r.signed && !r.sig_ok).length
check(fromG.length > 0 && unsignedFromG === 0 && badSig === 0, `all ${fromG.length} frames from gatsbi signed and authentic`)
const acksFor512 = r1.filter(r => fromGatsbi(r) && r.msgid === 77 && r.command === 512)
check(r1.filter(r => r.kind === 'tx_injected' && !r.signed).length === INJECT_UNSIGNED, `peer injected ${INJECT_UNSIGNED} unsigned COMMAND_LONG`)
check(acksFor512.length === 1 && acksFor512[0].result === 3, `only the signed injected COMMAND_LONG was answered (${acksFor512.length} ACK, MAV_RESULT_UNSUPPORTED)`)
const retries = r1.filter(r => fromGatsbi(r) && r.msgid === 76 && r.confirmation > 0).length
notes.push(`info COMMAND_LONG retransmissions seen by the peer: ${retries}`)

check(r2.filter(r => fromGatsbi(r) && r.msgid === 0).length >= 2, `restarted peer receives gatsbi's heartbeats (${r2.filter(r => fromGatsbi(r) && r.msgid === 0).length})`)
check(r2.some(r => fromGatsbi(r) && r.msgid === 76 && r.command === 511), 'telemetry rates requested again after the link resumed')

// ---- gatsbi's counters and flight log ----
const counterLine = (gLines.find(l => l.line.startsWith('mavlink: ')) || { line: '' }).line
const counter = k => { const m = counterLine.match(new RegExp(`\\b${k}=(\\d+)`)); return m ? Number(m[1]) : null }
check(counter('unsigned_command_long_rejected') === INJECT_UNSIGNED, `gatsbi counted ${counter('unsigned_command_long_rejected')} unsigned COMMAND_LONG rejected (expected ${INJECT_UNSIGNED})`)
check(counter('losses') === 1 && counter('regains') === 1, `gatsbi counted losses=${counter('losses')} regains=${counter('regains')}`)
check(counter('bad_signature') === 0, `no bad signatures from the peer (${counter('bad_signature')})`)

const logDir = path.join(out, 'log')
const logs = fs.existsSync(logDir) ? fs.readdirSync(logDir).filter(f => f.endsWith('.log')) : []
if (check(logs.length === 1, `one flight log (${logs.join(', ')})`) && args['gatsbi-log'] && fs.existsSync(args['gatsbi-log'])) {
  const csv = path.join(out, 'log-csv')
  const r = spawnSync(args['gatsbi-log'], [path.join(logDir, logs[0]), '--csv', csv], { encoding: 'utf8' })
  const textCsv = path.join(csv, 'text.csv')
  if (check(r.status === 0 && fs.existsSync(textCsv), `gatsbi-log converted the flight log (${(r.stderr || '').trim()})`)) {
    const text = fs.readFileSync(textCsv, 'utf8')
    for (const needle of ['link: lost', 'link: regained', 'waypoint 3 of 3 reached', 'mode: takeoff -> guided', 'command: set_mode (176) accepted'])
      check(text.includes(needle), `flight log has "${needle}"`)
  }
}

for (const n of notes) console.log(`bench: ${n}`)
for (const f of failures) console.log(`bench: ${f}`)
console.log(`bench: heartbeat ${hbRate.toFixed(3)} Hz, setpoints ${spRate.toFixed(2)} Hz (max gap ${maxGap.toFixed(1)} ms), ` +
  `loss detected in ${lossMs === null ? '-' : lossMs.toFixed(0)} ms, total ${((now() - t0) / 1000).toFixed(1)} s, run folder ${out}`)
console.log(`${notes.filter(n => n.startsWith('ok')).length} passed, ${failures.length} failed`)
process.exit(failures.length === 0 ? 0 : 1)
