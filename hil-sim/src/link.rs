//! Byte links to the firmware, and a reader thread that decodes what comes back.
//!
//! | spec | link |
//! |---|---|
//! | `stdout` | the process's standard output (pipe it into anything); nothing comes back |
//! | `tcp:HOST:PORT` | TCP client; QEMU's emulated UART on a chardev socket server (`-serial tcp:127.0.0.1:PORT,server=on,wait=on`) is one |
//! | `listen:PORT` | TCP server on 127.0.0.1, serves one client (QEMU as a client: `-serial tcp:127.0.0.1:PORT`); port 0 picks a free one |
//! | `unix:PATH` | Unix socket client (QEMU: `-serial unix:PATH,server=on`) |
//! | `pty` | a new pseudo-terminal in raw mode; its slave path is announced (QEMU: `-serial /dev/pts/N`, or any serial program), streaming starts once the slave is opened |

use ringnet_core::wire::{DecodeStats, Frame, FrameDecoder};
use std::fmt;
use std::fs::File;
use std::io::{self, Read, Write};
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Which link to open.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LinkSpec {
    /// Standard output.
    Stdout,
    /// TCP client to `host:port`.
    Tcp(String),
    /// TCP server on 127.0.0.1 at this port (0: any free port).
    Listen(u16),
    /// Unix socket client.
    Unix(PathBuf),
    /// A new pseudo-terminal.
    Pty,
}

impl FromStr for LinkSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let usage = "use stdout, tcp:HOST:PORT, listen:PORT, unix:PATH or pty";
        let port = |p: &str| {
            p.parse::<u16>()
                .map_err(|_| format!("link {s:?}: {p:?} is not a port number (0 to 65535)"))
        };
        match s.split_once(':') {
            None if s == "stdout" || s == "-" => Ok(LinkSpec::Stdout),
            None if s == "pty" => Ok(LinkSpec::Pty),
            Some(("tcp", rest)) => match rest.rsplit_once(':') {
                Some((host, p)) if !host.is_empty() => {
                    port(p)?;
                    Ok(LinkSpec::Tcp(rest.to_string()))
                }
                _ => Err(format!(
                    "link {s:?}: give tcp:HOST:PORT (e.g. tcp:127.0.0.1:4444)"
                )),
            },
            Some(("listen", p)) => Ok(LinkSpec::Listen(port(p)?)),
            Some(("unix", p)) if !p.is_empty() => Ok(LinkSpec::Unix(PathBuf::from(p))),
            _ => Err(format!("{s:?} is not a link: {usage}")),
        }
    }
}

impl fmt::Display for LinkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkSpec::Stdout => f.write_str("stdout"),
            LinkSpec::Tcp(a) => write!(f, "tcp:{a}"),
            LinkSpec::Listen(p) => write!(f, "listen:{p}"),
            LinkSpec::Unix(p) => write!(f, "unix:{}", p.display()),
            LinkSpec::Pty => f.write_str("pty"),
        }
    }
}

/// How long [`open`] waits for the other end (a server to accept, a client to connect, a
/// pseudo-terminal's slave to be opened).
#[derive(Clone, Copy, Debug)]
pub struct OpenOptions {
    /// The wait limit.
    pub timeout: Duration,
}

impl Default for OpenOptions {
    fn default() -> Self {
        OpenOptions {
            timeout: Duration::from_secs(30),
        }
    }
}

/// An open link: where to write, and where replies come from (if they can).
pub struct Link {
    /// The byte sink.
    pub writer: Box<dyn Write + Send>,
    /// The byte source of replies (none for stdout).
    pub reader: Option<Box<dyn Read + Send>>,
    /// What it is, for messages (`tcp 127.0.0.1:4444`, `pty /dev/pts/3`).
    pub description: String,
    tcp: Option<TcpStream>,
}

impl fmt::Debug for Link {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Link")
            .field("description", &self.description)
            .finish_non_exhaustive()
    }
}

impl Link {
    /// Closes the sending direction of a TCP link (the peer reads end of file); other links
    /// are closed when dropped.
    pub fn shutdown_write(&self) -> io::Result<()> {
        match &self.tcp {
            Some(t) => t.shutdown(std::net::Shutdown::Write),
            None => Ok(()),
        }
    }
}

fn retry<T>(timeout: Duration, mut f: impl FnMut() -> io::Result<T>) -> io::Result<T> {
    let start = Instant::now();
    loop {
        match f() {
            Ok(x) => return Ok(x),
            Err(e) if start.elapsed() >= timeout => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

fn tcp_link(s: TcpStream, description: String) -> io::Result<Link> {
    s.set_nodelay(true)?;
    Ok(Link {
        writer: Box::new(s.try_clone()?),
        reader: Some(Box::new(s.try_clone()?)),
        description,
        tcp: Some(s),
    })
}

/// Opens `spec`. `ready` is told once the link can be reached from outside, before waiting
/// for the other end: `listening on 127.0.0.1:PORT` (the actual port), `pty /dev/pts/N`.
pub fn open(spec: &LinkSpec, opts: &OpenOptions, ready: &mut dyn FnMut(&str)) -> io::Result<Link> {
    match spec {
        LinkSpec::Stdout => Ok(Link {
            writer: Box::new(io::stdout()),
            reader: None,
            description: "stdout".into(),
            tcp: None,
        }),
        LinkSpec::Tcp(addr) => {
            let addrs: Vec<_> = addr.to_socket_addrs()?.collect();
            let s = retry(opts.timeout, || {
                let mut last = io::Error::new(io::ErrorKind::NotFound, "no address");
                for a in &addrs {
                    match TcpStream::connect_timeout(a, opts.timeout) {
                        Ok(s) => return Ok(s),
                        Err(e) => last = e,
                    }
                }
                Err(last)
            })
            .map_err(|e| io::Error::new(e.kind(), format!("cannot connect to {addr}: {e}")))?;
            tcp_link(s, format!("tcp {addr}"))
        }
        LinkSpec::Listen(port) => {
            let l = TcpListener::bind(("127.0.0.1", *port))?;
            let a = l.local_addr()?;
            ready(&format!("listening on {a}"));
            l.set_nonblocking(true)?;
            let (s, peer) = retry(opts.timeout, || l.accept()).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("no client connected to {a} within {:?}: {e}", opts.timeout),
                )
            })?;
            s.set_nonblocking(false)?;
            tcp_link(s, format!("tcp {a} (client {peer})"))
        }
        LinkSpec::Unix(path) => {
            let s = retry(opts.timeout, || UnixStream::connect(path)).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot connect to {}: {e}", path.display()),
                )
            })?;
            Ok(Link {
                writer: Box::new(s.try_clone()?),
                reader: Some(Box::new(s)),
                description: format!("unix {}", path.display()),
                tcp: None,
            })
        }
        LinkSpec::Pty => {
            let pty = Pty::open()?;
            ready(&format!("pty {}", pty.slave.display()));
            pty.wait_for_peer(opts.timeout)?;
            let description = format!("pty {}", pty.slave.display());
            Ok(Link {
                reader: Some(Box::new(pty.master.try_clone()?)),
                writer: Box::new(pty.master),
                description,
                tcp: None,
            })
        }
    }
}

/// The master side of a new pseudo-terminal, in raw mode.
#[derive(Debug)]
pub struct Pty {
    /// The master.
    pub master: File,
    /// The slave's path (`/dev/pts/N`).
    pub slave: PathBuf,
}

fn last_os_error(what: &str) -> io::Error {
    let e = io::Error::last_os_error();
    io::Error::new(e.kind(), format!("{what}: {e}"))
}

impl Pty {
    /// `posix_openpt`, `grantpt`, `unlockpt`, `ptsname`, and raw mode (no echo, no line
    /// editing, no CR/LF translation: bytes pass unchanged both ways).
    pub fn open() -> io::Result<Pty> {
        use std::os::fd::FromRawFd;
        // SAFETY: plain libc calls on a descriptor this function owns; the name buffer is
        // large enough for ptsname_r and NUL-terminated by it on success.
        unsafe {
            let fd = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY | libc::O_CLOEXEC);
            if fd < 0 {
                return Err(last_os_error("posix_openpt"));
            }
            let master = File::from_raw_fd(fd);
            if libc::grantpt(fd) != 0 {
                return Err(last_os_error("grantpt"));
            }
            if libc::unlockpt(fd) != 0 {
                return Err(last_os_error("unlockpt"));
            }
            let mut name = [0 as libc::c_char; 128];
            if libc::ptsname_r(fd, name.as_mut_ptr(), name.len()) != 0 {
                return Err(last_os_error("ptsname_r"));
            }
            let slave = std::ffi::CStr::from_ptr(name.as_ptr())
                .to_string_lossy()
                .into_owned();
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(fd, &mut t) != 0 {
                return Err(last_os_error("tcgetattr"));
            }
            libc::cfmakeraw(&mut t);
            if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
                return Err(last_os_error("tcsetattr"));
            }
            // Open and close the slave once: from then on the master reports hang-up until
            // a peer opens it (before the first open it does not), see `wait_for_peer`.
            drop(
                std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .open(&slave)?,
            );
            Ok(Pty {
                master,
                slave: PathBuf::from(slave),
            })
        }
    }

    /// Waits until some process has the slave open (the master reports hang-up until then).
    pub fn wait_for_peer(&self, timeout: Duration) -> io::Result<()> {
        use std::os::fd::AsRawFd;
        let start = Instant::now();
        loop {
            let mut p = libc::pollfd {
                fd: self.master.as_raw_fd(),
                events: libc::POLLOUT,
                revents: 0,
            };
            // SAFETY: one valid pollfd, zero timeout.
            let n = unsafe { libc::poll(&mut p, 1, 0) };
            if n < 0 {
                return Err(last_os_error("poll"));
            }
            if p.revents & libc::POLLHUP == 0 {
                return Ok(());
            }
            if start.elapsed() >= timeout {
                return Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    format!(
                        "nobody opened {} within {:?}",
                        self.slave.display(),
                        timeout
                    ),
                ));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Puts an open terminal (e.g. a pty slave opened by a test) into raw mode.
pub fn make_raw(f: &File) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    // SAFETY: termios calls on a valid descriptor.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(f.as_raw_fd(), &mut t) != 0 {
            return Err(last_os_error("tcgetattr"));
        }
        libc::cfmakeraw(&mut t);
        if libc::tcsetattr(f.as_raw_fd(), libc::TCSANOW, &t) != 0 {
            return Err(last_os_error("tcsetattr"));
        }
    }
    Ok(())
}

/// What came back over a link so far.
#[derive(Clone, Debug, Default)]
pub struct Received {
    /// Every byte.
    pub bytes: Vec<u8>,
    /// The frames decoded, in order.
    pub frames: Vec<Frame>,
    /// When each frame's last byte was read (same order as `frames`).
    pub arrivals: Vec<Instant>,
    /// The decoder's counts.
    pub stats: DecodeStats,
    /// The link reached end of file (or failed: see `error`).
    pub closed: bool,
    /// A read error, if one ended the reader.
    pub error: Option<String>,
}

/// A thread that reads a link's replies and decodes them as frames.
#[derive(Clone, Debug)]
pub struct Replies {
    state: Arc<(Mutex<Received>, Condvar)>,
}

impl Replies {
    /// Starts reading `reader` on a new thread (it ends at end of file or on an error).
    pub fn spawn(mut reader: Box<dyn Read + Send>) -> Replies {
        let state = Arc::new((Mutex::new(Received::default()), Condvar::new()));
        let s = state.clone();
        std::thread::spawn(move || {
            let mut dec = FrameDecoder::new();
            let mut buf = [0u8; 4096];
            loop {
                let r = reader.read(&mut buf);
                let (lock, cv) = &*s;
                let mut st = lock.lock().unwrap_or_else(|p| p.into_inner());
                match r {
                    Ok(0) => st.closed = true,
                    Ok(n) => {
                        st.bytes.extend_from_slice(&buf[..n]);
                        let now = Instant::now();
                        for f in dec.feed(&buf[..n]).flatten() {
                            st.frames.push(f);
                            st.arrivals.push(now);
                        }
                        st.stats = dec.stats();
                    }
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => {
                        st.closed = true;
                        // A pty master reads EIO once the slave is closed: that is its EOF.
                        if e.raw_os_error() != Some(libc::EIO) {
                            st.error = Some(e.to_string());
                        }
                    }
                }
                let closed = st.closed;
                drop(st);
                cv.notify_all();
                if closed {
                    return;
                }
            }
        });
        Replies { state }
    }

    /// A copy of what was received so far.
    pub fn snapshot(&self) -> Received {
        self.state
            .0
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Waits until `done` holds for what was received, the link closes, or `timeout` passes;
    /// returns whether `done` holds.
    pub fn wait_until(&self, timeout: Duration, done: impl Fn(&Received) -> bool) -> bool {
        let (lock, cv) = &*self.state;
        let deadline = Instant::now() + timeout;
        let mut st = lock.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            if done(&st) {
                return true;
            }
            let now = Instant::now();
            if st.closed || now >= deadline {
                return false;
            }
            st = cv
                .wait_timeout(st, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::OpenOptions as FileOptions;

    fn bytes() -> Vec<u8> {
        // Every byte value, several times, including 0x00, CR, LF and the terminal's control
        // characters (raw mode must pass them unchanged).
        (0..4096u32).map(|i| (i * 7 + i / 256) as u8).collect()
    }

    #[test]
    fn specs_parse() {
        assert_eq!("stdout".parse::<LinkSpec>().unwrap(), LinkSpec::Stdout);
        assert_eq!(
            "tcp:127.0.0.1:4444".parse::<LinkSpec>().unwrap(),
            LinkSpec::Tcp("127.0.0.1:4444".into())
        );
        assert_eq!("listen:0".parse::<LinkSpec>().unwrap(), LinkSpec::Listen(0));
        assert_eq!("pty".parse::<LinkSpec>().unwrap(), LinkSpec::Pty);
        assert_eq!(
            "unix:/x/y".parse::<LinkSpec>().unwrap(),
            LinkSpec::Unix("/x/y".into())
        );
        for (bad, needle) in [
            ("serial", "is not a link"),
            ("tcp:4444", "tcp:HOST:PORT"),
            ("listen:99999", "port number"),
            ("tcp:h:x", "port number"),
        ] {
            let e = bad.parse::<LinkSpec>().unwrap_err();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn tcp_listen_and_connect_are_byte_exact_both_ways() {
        let data = bytes();
        let (tx, rx) = std::sync::mpsc::channel();
        let server = std::thread::spawn(move || {
            let mut l = open(&LinkSpec::Listen(0), &OpenOptions::default(), &mut |m| {
                tx.send(m.to_string()).unwrap()
            })
            .unwrap();
            let mut got = vec![0u8; 4096];
            l.reader.as_mut().unwrap().read_exact(&mut got).unwrap();
            // Echo it back.
            l.writer.write_all(&got).unwrap();
            l.writer.flush().unwrap();
            got
        });
        let msg = rx.recv().unwrap();
        let addr = msg.trim_start_matches("listening on ").to_string();
        let mut c = open(&LinkSpec::Tcp(addr), &OpenOptions::default(), &mut |_| {}).unwrap();
        let replies = Replies::spawn(c.reader.take().unwrap());
        c.writer.write_all(&data).unwrap();
        c.writer.flush().unwrap();
        assert_eq!(server.join().unwrap(), data);
        assert!(replies.wait_until(Duration::from_secs(10), |r| r.bytes.len() >= 4096));
        let r = replies.snapshot();
        assert_eq!(r.bytes, data);
        // The echo decodes as garbage, counted, not a panic.
        assert_eq!(r.stats.frames, 0);
    }

    #[test]
    fn pty_is_byte_exact_both_ways() {
        let data = bytes();
        let pty = Pty::open().unwrap();
        assert!(pty.slave.starts_with("/dev/pts"), "{:?}", pty.slave);
        // Nobody has the slave open yet.
        assert!(pty.wait_for_peer(Duration::from_millis(50)).is_err());
        let slave_path = pty.slave.clone();
        let reader = std::thread::spawn(move || {
            let mut s = FileOptions::new()
                .read(true)
                .write(true)
                .open(&slave_path)
                .unwrap();
            // No make_raw here: the master's raw mode (set by Pty::open) must be enough.
            let mut got = vec![0u8; 4096];
            s.read_exact(&mut got).unwrap();
            s.write_all(b"\x00back\x00\n\r").unwrap();
            s.flush().unwrap();
            std::thread::sleep(Duration::from_millis(100));
            got
        });
        pty.wait_for_peer(Duration::from_secs(10)).unwrap();
        let mut master = pty.master.try_clone().unwrap();
        let replies = Replies::spawn(Box::new(pty.master));
        master.write_all(&data).unwrap();
        master.flush().unwrap();
        assert_eq!(reader.join().unwrap(), data);
        assert!(replies.wait_until(Duration::from_secs(10), |r| r.bytes.len() >= 8));
        assert_eq!(replies.snapshot().bytes, b"\x00back\x00\n\r");
        // The slave closed: the reader sees it as end of file, not an error.
        assert!(replies.wait_until(Duration::from_secs(10), |r| r.closed));
        assert_eq!(replies.snapshot().error, None);
    }

    /// A megabyte of seeded random bytes through a TCP link into the reply reader's decoder:
    /// no panic, no hang, and it counts exactly what the accounting predicts.
    #[test]
    fn a_megabyte_of_random_bytes_into_the_reply_decoder() {
        let mut rng = ringnet_core::sensors::Rng::new(99, 0);
        let noise: Vec<u8> = (0..1 << 17)
            .flat_map(|_| rng.next_u64().to_le_bytes())
            .collect();
        assert_eq!(noise.len(), 1 << 20);
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap();
        let sender = {
            let noise = noise.clone();
            std::thread::spawn(move || {
                let (mut s, _) = l.accept().unwrap();
                s.write_all(&noise).unwrap();
                // Closing ends the stream: the reader sees end of file.
            })
        };
        let mut c = open(
            &LinkSpec::Tcp(addr.to_string()),
            &OpenOptions::default(),
            &mut |_| {},
        )
        .unwrap();
        let start = Instant::now();
        let replies = Replies::spawn(c.reader.take().unwrap());
        assert!(replies.wait_until(Duration::from_secs(60), |r| r.closed));
        sender.join().unwrap();
        let r = replies.snapshot();
        assert_eq!(r.bytes, noise);
        assert_eq!(r.error, None);
        let a = crate::faults::account(&[], &noise);
        assert_eq!(r.stats.bad() as u64, a.bad_frames, "{:?} vs {a}", r.stats);
        assert_eq!(r.stats.frames, 0);
        assert!(a.bad_frames > 3000, "{a}");
        assert!(start.elapsed() < Duration::from_secs(30));
    }

    #[test]
    fn connect_to_nothing_fails_with_the_address() {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = l.local_addr().unwrap().port();
        drop(l);
        let e = open(
            &LinkSpec::Tcp(format!("127.0.0.1:{port}")),
            &OpenOptions {
                timeout: Duration::from_millis(100),
            },
            &mut |_| {},
        )
        .unwrap_err();
        assert!(e.to_string().contains(&format!("127.0.0.1:{port}")), "{e}");
    }
}
