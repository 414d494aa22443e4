//! A local HTTP server that answers each connection with a canned JSON body: the tests of the
//! OpenAI-compatible chat responder talk to it instead of the internet.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::JoinHandle;
use std::time::Duration;

/// Serves `bodies` (HTTP 200, JSON) to successive connections on 127.0.0.1, one request each,
/// each request read within `read_timeout`; returns the server's base URL and its thread.
///
/// # Panics
/// When no local port can be bound.
pub fn serve(bodies: Vec<String>, read_timeout: Duration) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
    let url = format!("http://{}", listener.local_addr().expect("a bound address"));
    let thread = std::thread::spawn(move || {
        for body in bodies {
            let Ok((stream, _)) = listener.accept() else {
                return;
            };
            if stream.set_read_timeout(Some(read_timeout)).is_err()
                || read_request(&stream).is_none()
            {
                continue;
            }
            answer(stream, &body);
        }
    });
    (url, thread)
}

/// Reads one request (its headers and a `Content-Length` body); `None` when it cannot be read.
fn read_request(stream: &TcpStream) -> Option<()> {
    let mut reader = BufReader::new(stream);
    let mut length = 0usize;
    loop {
        let mut line = String::new();
        reader.read_line(&mut line).ok()?;
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':') {
            if name.trim().eq_ignore_ascii_case("content-length") {
                length = value.trim().parse().ok()?;
            }
        }
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()
}

/// Answers with `body` and closes, after letting the client finish reading.
fn answer(mut stream: TcpStream, body: &str) {
    let head = format!(
        "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\
         Connection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.flush();
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(2)));
    let _ = stream.read_to_end(&mut Vec::new());
}
