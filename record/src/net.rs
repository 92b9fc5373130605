//! TCP for the network devices (HTTP cameras, OpenIGTLink servers): a connection to the first
//! of a host's addresses that answers, with the timeouts the sources read with.

use std::io;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// Connects to `host:port` (each of its addresses in turn, each within `connect_timeout`),
/// without Nagle's delay, reads returning after `read_timeout` without data.
///
/// # Errors
///
/// The host has no address, or none of them accepted (the last address's error).
pub(crate) fn connect_tcp(
    host: &str,
    port: u16,
    connect_timeout: Duration,
    read_timeout: Duration,
) -> io::Result<TcpStream> {
    let addrs: Vec<SocketAddr> = (host, port).to_socket_addrs()?.collect();
    let mut last = io::Error::new(io::ErrorKind::NotFound, "no address for the host");
    for a in addrs {
        match TcpStream::connect_timeout(&a, connect_timeout) {
            Ok(stream) => {
                stream.set_nodelay(true)?;
                stream.set_read_timeout(Some(read_timeout))?;
                return Ok(stream);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}
