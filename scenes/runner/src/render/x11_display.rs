//! The X11 display a window opens on: found from `DISPLAY`, greeted with the protocol's
//! connection setup, and held while winit connects so that the server cannot reset under it.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::time::Duration;

/// How long the server has to answer the connection setup (s). A loaded machine answers
/// in milliseconds; a server that says nothing for this long will not serve a window.
const ANSWER_WITHIN_S: u64 = 5;

/// Tries of the setup before giving up: a server regenerating after its last client left
/// closes new connections once, then serves them.
const TRIES: u32 = 4;

/// A connection an X server accepted, kept open while the window's own connection is made.
///
/// An X server resets when its last client leaves; one whose only client was a probe
/// would reset just as winit connects, and Xlib reports that as "cannot open display".
/// Holding this until the window is open keeps a client on the server through it.
#[derive(Debug)]
pub struct DisplayHold {
    _connection: Option<UnixStream>,
}

/// The local socket of `display` (`:N`, `:N.S`, `unix:N`), or `None` for a remote one
/// (left to Xlib).
pub fn local_socket(display: &str) -> Option<String> {
    let (host, rest) = display.rsplit_once(':')?;
    let number = rest.split('.').next().unwrap_or("");
    (host.is_empty() || host == "unix").then(|| format!("/tmp/.X11-unix/X{number}"))
}

/// Why no window can be opened on this machine's `DISPLAY`, or the accepted connection.
///
/// A local server must answer the protocol's setup; one that refuses for want of
/// credentials is left to Xlib, which sends the user's cookie.
pub fn open() -> Result<DisplayHold, String> {
    let Some(display) = std::env::var_os("DISPLAY") else {
        return Err(if std::env::var_os("WAYLAND_DISPLAY").is_some() {
            "only X11 windows are compiled in and DISPLAY is not set (start XWayland, or set DISPLAY)".into()
        } else {
            "there is no display here (DISPLAY is not set)".into()
        });
    };
    let display = display.to_string_lossy().into_owned();
    let Some(socket) = local_socket(&display) else {
        return Ok(DisplayHold { _connection: None });
    };
    let mut last = String::new();
    for attempt in 0..TRIES {
        if attempt > 0 {
            std::thread::sleep(Duration::from_millis(100 << attempt));
        }
        match greet(&socket) {
            Ok(Setup::Accepted(stream)) => {
                return Ok(DisplayHold {
                    _connection: Some(stream),
                });
            }
            Ok(Setup::WantsCredentials) => return Ok(DisplayHold { _connection: None }),
            Ok(Setup::Refused(reason)) => {
                return Err(format!("the X server on DISPLAY={display} refuses clients: {reason}"));
            }
            Err(Unanswered::NoServer(e)) => {
                return Err(format!("no X server answers on DISPLAY={display} ({socket}: {e})"));
            }
            Err(Unanswered::Closed(why)) => last = why,
        }
    }
    Err(format!(
        "the X server on DISPLAY={display} ({socket}) did not complete a connection in {TRIES} tries: {last}"
    ))
}

/// What a server said to the connection setup.
#[derive(Debug)]
pub enum Setup {
    /// It accepted the connection (kept open).
    Accepted(UnixStream),
    /// It wants credentials this greeting did not send.
    WantsCredentials,
    /// It refused, for this reason.
    Refused(String),
}

/// Why a server said nothing.
#[derive(Debug)]
pub enum Unanswered {
    /// Nothing listens on the socket.
    NoServer(std::io::Error),
    /// The connection closed or timed out before the answer (worth another try).
    Closed(String),
}

/// Sends the X11 connection setup (protocol 11.0, no credentials) on `socket` and reads
/// the answer's head, as Xlib's first exchange with a server does.
pub fn greet(socket: &str) -> Result<Setup, Unanswered> {
    let mut stream = UnixStream::connect(socket).map_err(Unanswered::NoServer)?;
    let closed = |e: std::io::Error| Unanswered::Closed(e.to_string());
    stream
        .set_read_timeout(Some(Duration::from_secs(ANSWER_WITHIN_S)))
        .map_err(closed)?;
    // 'l': little-endian; major 11, minor 0; no authorisation name or data.
    let request = [b'l', 0, 11, 0, 0, 0, 0, 0, 0, 0, 0, 0];
    stream.write_all(&request).map_err(closed)?;
    let mut head = [0u8; 8];
    stream.read_exact(&mut head).map_err(closed)?;
    let extra_words = u16::from_le_bytes([head[6], head[7]]) as usize;
    match head[0] {
        1 => {
            stream.set_read_timeout(None).map_err(closed)?;
            Ok(Setup::Accepted(stream))
        }
        status => {
            let mut extra = vec![0u8; extra_words * 4];
            stream.read_exact(&mut extra).map_err(closed)?;
            // A refusal's reason has its length in the second byte; Authenticate's fills
            // the extra data.
            let len = if status == 0 {
                (head[1] as usize).min(extra.len())
            } else {
                extra.len()
            };
            let reason = String::from_utf8_lossy(&extra[..len])
                .trim_end_matches('\0')
                .trim()
                .to_string();
            if status == 2 || reason.to_ascii_lowercase().contains("authoriz") {
                Ok(Setup::WantsCredentials)
            } else {
                Ok(Setup::Refused(reason))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::net::UnixListener;

    /// A fake server on a temporary socket that answers the setup with `answer`.
    fn server_answering(answer: Vec<u8>) -> (tempfile::TempDir, String, std::thread::JoinHandle<()>) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("X0").to_string_lossy().into_owned();
        let listener = UnixListener::bind(&path).unwrap();
        let serve = std::thread::spawn(move || {
            let (mut client, _) = listener.accept().unwrap();
            let mut request = [0u8; 12];
            client.read_exact(&mut request).unwrap();
            assert_eq!(&request[..4], &[b'l', 0, 11, 0], "little-endian, protocol 11");
            if !answer.is_empty() {
                client.write_all(&answer).unwrap();
            }
        });
        (dir, path, serve)
    }

    /// A refusal's answer; its padding is not zeros (the protocol leaves it unused).
    fn refusal(reason: &str) -> Vec<u8> {
        let mut padded = reason.as_bytes().to_vec();
        padded.resize(reason.len().div_ceil(4) * 4, b'#');
        let words = (padded.len() / 4) as u16;
        let mut answer = vec![0, reason.len() as u8, 11, 0, 0, 0];
        answer.extend(words.to_le_bytes());
        answer.extend(padded);
        answer
    }

    #[test]
    fn an_accepting_server_s_connection_is_kept() {
        let (_dir, path, serve) = server_answering(vec![1, 0, 11, 0, 0, 0, 0, 0]);
        assert!(matches!(greet(&path), Ok(Setup::Accepted(_))));
        serve.join().unwrap();
    }

    #[test]
    fn a_refusal_gives_the_server_s_reason() {
        // 33 characters: three bytes of padding follow the reason.
        let (_dir, path, serve) = server_answering(refusal("Maximum number of clients reached"));
        match greet(&path) {
            Ok(Setup::Refused(reason)) => assert_eq!(reason, "Maximum number of clients reached"),
            other => panic!("{other:?}"),
        }
        serve.join().unwrap();
    }

    #[test]
    fn a_server_wanting_a_cookie_is_left_to_xlib() {
        let (_dir, path, serve) = server_answering(refusal(
            "Authorization required, but no authorization protocol specified",
        ));
        assert!(matches!(greet(&path), Ok(Setup::WantsCredentials)));
        serve.join().unwrap();
    }

    #[test]
    fn a_server_that_hangs_up_is_tried_again_and_nothing_listening_is_no_server() {
        let (dir, path, serve) = server_answering(Vec::new());
        assert!(matches!(greet(&path), Err(Unanswered::Closed(_))));
        serve.join().unwrap();
        drop(dir);
        assert!(matches!(greet(&path), Err(Unanswered::NoServer(_))));
    }

    #[test]
    fn local_displays_have_sockets_and_remote_ones_do_not() {
        assert_eq!(local_socket(":3").as_deref(), Some("/tmp/.X11-unix/X3"));
        assert_eq!(local_socket(":3.1").as_deref(), Some("/tmp/.X11-unix/X3"));
        assert_eq!(local_socket("unix:7").as_deref(), Some("/tmp/.X11-unix/X7"));
        assert_eq!(local_socket("lab-pc:0"), None);
        assert_eq!(local_socket("nonsense"), None);
    }
}
