//! Transport 2: the same deltas as postcard messages over Unix domain stream sockets.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::time::{Duration, Instant};

use crate::{ExchangeAgent, LockStep, PHASE_DEADLINE, WorkerArgs, Workers, cpu_seconds};
use anyhow::{Result, anyhow, bail};
use protocol::delta;
use serde::{Deserialize, Serialize};

/// Control frames between the socket coordinator and its agents: `[kind, tick]` down,
/// `[kind, value]` up.
pub(crate) const CTL_WRITE: u64 = 1;
pub(crate) const CTL_READ: u64 = 2;
pub(crate) const CTL_END: u64 = 3;
pub(crate) const CTL_CONNECT: u64 = 4;

pub(crate) fn send_ctl(s: &mut UnixStream, kind: u64, value: u64) -> Result<()> {
    let mut frame = [0u8; 16];
    frame[..8].copy_from_slice(&kind.to_le_bytes());
    frame[8..].copy_from_slice(&value.to_le_bytes());
    s.write_all(&frame)?;
    Ok(())
}

pub(crate) fn recv_ctl(s: &mut UnixStream) -> Result<(u64, u64)> {
    let mut frame = [0u8; 16];
    s.read_exact(&mut frame)?;
    let word = |r: std::ops::Range<usize>| u64::from_le_bytes(frame[r].try_into().expect("8"));
    Ok((word(0..8), word(8..16)))
}

pub(crate) struct SocketLockStep {
    /// By agent id.
    pub(crate) agents: Vec<UnixStream>,
}

impl SocketLockStep {
    pub(crate) fn accept(
        control: &UnixListener,
        team: usize,
        workers: &mut Workers,
    ) -> Result<SocketLockStep> {
        control.set_nonblocking(true)?;
        let mut agents: Vec<Option<UnixStream>> = (0..team).map(|_| None).collect();
        let until = Instant::now() + PHASE_DEADLINE;
        while agents.iter().any(Option::is_none) {
            match control.accept() {
                Ok((mut s, _)) => {
                    s.set_nonblocking(false)?;
                    let (_, id) = recv_ctl(&mut s)?;
                    let slot = agents
                        .get_mut(id as usize)
                        .ok_or_else(|| anyhow!("agent id {id}"))?;
                    *slot = Some(s);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    for (i, c) in workers.0.iter_mut().enumerate() {
                        if let Some(status) = c.try_wait()? {
                            bail!("socket agent {i} ended at start-up: {status}");
                        }
                    }
                    if Instant::now() > until {
                        bail!("socket agents did not connect");
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                Err(e) => return Err(e.into()),
            }
        }
        let mut lock = SocketLockStep {
            agents: agents.into_iter().map(|s| s.expect("all")).collect(),
        };
        // Every agent listens now: connect the mesh.
        lock.round(CTL_CONNECT, 0)?;
        Ok(lock)
    }

    pub(crate) fn round(&mut self, kind: u64, tick: u64) -> Result<Vec<f64>> {
        for s in &mut self.agents {
            send_ctl(s, kind, tick)?;
        }
        self.agents
            .iter_mut()
            .map(|s| recv_ctl(s).map(|(_, v)| f64::from_bits(v)))
            .collect()
    }
}

impl LockStep for SocketLockStep {
    fn phase(&mut self, tick: u64, read: bool) -> Result<Vec<f64>> {
        self.round(if read { CTL_READ } else { CTL_WRITE }, tick)
    }

    fn end(&mut self, tick: u64) -> Result<Vec<f64>> {
        self.round(CTL_END, tick)
    }
}

/// A delta as the conventional design sends it: a serde message.
#[derive(Serialize, Deserialize)]
pub(crate) struct DeltaMessage {
    pub(crate) tick: u64,
    pub(crate) robot: u32,
    pub(crate) labels: Vec<u32>,
    pub(crate) maps: Vec<MapMessage>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct MapMessage {
    pub(crate) from: u32,
    pub(crate) tiles: Vec<TileMessage>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct TileMessage {
    pub(crate) index: u32,
    pub(crate) version: u32,
    pub(crate) values: Vec<f32>,
}

impl DeltaMessage {
    pub(crate) fn from_words(tick: u64, robot: usize, team: usize, words: &[u32]) -> DeltaMessage {
        let mut at = team;
        let maps = (0..team)
            .map(|_| {
                let (from, count) = (words[at], words[at + 1] as usize);
                at += 2;
                let tiles = (0..count)
                    .map(|_| {
                        let w = &words[at..at + delta::TILE_WORDS];
                        at += delta::TILE_WORDS;
                        TileMessage {
                            index: w[0],
                            version: w[1],
                            values: w[2..].iter().map(|v| f32::from_bits(*v)).collect(),
                        }
                    })
                    .collect();
                MapMessage { from, tiles }
            })
            .collect();
        DeltaMessage {
            tick,
            robot: robot as u32,
            labels: words[..team].to_vec(),
            maps,
        }
    }

    /// Back to the checked layout the merge reads.
    pub(crate) fn into_words(self) -> Vec<u32> {
        let mut w = self.labels;
        for m in self.maps {
            w.push(m.from);
            w.push(m.tiles.len() as u32);
            for t in m.tiles {
                w.push(t.index);
                w.push(t.version);
                w.extend(t.values.iter().map(|v| v.to_bits()));
            }
        }
        w
    }
}

pub(crate) fn socket_worker(args: &WorkerArgs, agent: &mut ExchangeAgent) -> Result<()> {
    let dir = Path::new(&args.rendezvous);
    let team = args.workload.agents;
    let me = args.id;
    let data = UnixListener::bind(dir.join(format!("a{me}")))?;
    let mut ctl = UnixStream::connect(dir.join("ctl"))?;
    send_ctl(&mut ctl, 0, me as u64)?;
    let (kind, _) = recv_ctl(&mut ctl)?;
    if kind != CTL_CONNECT {
        bail!("expected the connect order");
    }
    // The mesh: a stream to every peer, and one from every peer (it says who it is).
    let mut out: Vec<UnixStream> = Vec::new();
    for j in (0..team).filter(|j| *j != me) {
        let mut s = UnixStream::connect(dir.join(format!("a{j}")))?;
        s.write_all(&(me as u32).to_le_bytes())?;
        out.push(s);
    }
    let mut inbound: Vec<Option<UnixStream>> = (0..team).map(|_| None).collect();
    for _ in 0..team - 1 {
        let (mut s, _) = data.accept()?;
        let mut id = [0u8; 4];
        s.read_exact(&mut id)?;
        let j = u32::from_le_bytes(id) as usize;
        *inbound.get_mut(j).ok_or_else(|| anyhow!("peer id {j}"))? = Some(s);
    }
    send_ctl(&mut ctl, CTL_CONNECT, 0)?;
    // Sends run on their own thread, so that reads in id order cannot deadlock.
    let (to_writer, from_main) = std::sync::mpsc::channel::<std::sync::Arc<Vec<u8>>>();
    let (written, writes_done) = std::sync::mpsc::channel::<std::io::Result<()>>();
    let writer = std::thread::spawn(move || {
        for frame in from_main {
            let r = out.iter_mut().try_for_each(|s| s.write_all(&frame));
            if written.send(r).is_err() {
                return;
            }
        }
    });
    let mut pending_write = false;
    let mut frame = Vec::new();
    loop {
        let (kind, tick) = recv_ctl(&mut ctl)?;
        match kind {
            CTL_WRITE => {
                agent.advance(tick);
                let words = agent.sample(tick);
                let message = DeltaMessage::from_words(tick, me, team, &words);
                let bytes = postcard::to_allocvec(&message)?;
                let mut framed = Vec::with_capacity(bytes.len() + 4);
                framed.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
                framed.extend_from_slice(&bytes);
                let n = framed.len();
                to_writer
                    .send(std::sync::Arc::new(framed))
                    .map_err(|_| anyhow!("the writer thread ended"))?;
                pending_write = true;
                send_ctl(&mut ctl, CTL_WRITE, (n as f64).to_bits())?;
            }
            CTL_READ => {
                let mut payloads = Vec::with_capacity(team - 1);
                for (j, s) in inbound.iter_mut().enumerate() {
                    let Some(s) = s else { continue };
                    let mut len = [0u8; 4];
                    s.read_exact(&mut len)?;
                    frame.resize(u32::from_le_bytes(len) as usize, 0);
                    s.read_exact(&mut frame)?;
                    let m: DeltaMessage = postcard::from_bytes(&frame)
                        .map_err(|e| anyhow!("peer {j}'s message: {e}"))?;
                    if m.tick != tick || m.robot as usize != j {
                        bail!("peer {j} sent tick {} as {}", m.tick, m.robot);
                    }
                    payloads.push((j, m.into_words()));
                }
                if std::mem::take(&mut pending_write) {
                    writes_done.recv()??;
                }
                let peers: Vec<(usize, &[u32])> =
                    payloads.iter().map(|(j, w)| (*j, &w[..])).collect();
                let updated = agent.take(tick, &peers)?;
                send_ctl(&mut ctl, CTL_READ, (updated as f64).to_bits())?;
            }
            CTL_END => {
                drop(to_writer);
                let _ = writer.join();
                std::hint::black_box(agent.memory());
                send_ctl(&mut ctl, CTL_END, cpu_seconds().to_bits())?;
                return Ok(());
            }
            k => bail!("unknown control frame {k}"),
        }
    }
}
