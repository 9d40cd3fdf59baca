//! The server's receive buffer, sized for the scenario's rate: the kernel queues a
//! rig's datagrams there while the loop steps the controller, and drops what does not
//! fit — a local flood of garbage fills it as fast as the loop can drain it, and then the
//! rig's own samples are the ones dropped (counted as `lost`). The buffer holds
//! [`RECEIVE_BUFFER_S`] of the rig's samples at the kernel's accounting of a small
//! datagram; `--peer` and a firewall rule keep other senders out
//! (`docs/rig-protocol.md`, *Security*).

use std::net::UdpSocket;

/// Seconds of the rig's own samples the receive buffer holds.
pub const RECEIVE_BUFFER_S: f64 = 1.0;

/// What the Linux kernel charges a socket for one small datagram (its `truesize`: the
/// buffer and its bookkeeping, 768–2304 bytes on the kernels measured; the larger).
const BYTES_PER_DATAGRAM: usize = 2304;

/// Ask for a receive buffer of [`RECEIVE_BUFFER_S`] at one sample every `step_s`
/// (above `net.core.rmem_max` only with `CAP_NET_ADMIN`); the size the kernel granted
/// (bytes, as it reports it), or `None` where it cannot be asked.
pub fn size_receive_buffer(socket: &UdpSocket, step_s: f64) -> Option<u64> {
    let samples = (RECEIVE_BUFFER_S / step_s).ceil().clamp(1.0, 1e6) as usize;
    let wanted = (samples * BYTES_PER_DATAGRAM).min(i32::MAX as usize) as i32;
    imp::size(socket, wanted)
}

#[cfg(target_os = "linux")]
mod imp {
    use std::os::fd::AsRawFd;

    pub fn size(socket: &std::net::UdpSocket, wanted: i32) -> Option<u64> {
        let wanted = wanted as libc::c_int;
        let fd = socket.as_raw_fd();
        let set = |option| {
            // SAFETY: a valid socket and a pointer to an int of the size given.
            unsafe {
                libc::setsockopt(
                    fd,
                    libc::SOL_SOCKET,
                    option,
                    (&wanted as *const libc::c_int).cast(),
                    std::mem::size_of::<libc::c_int>() as libc::socklen_t,
                )
            }
        };
        // Past rmem_max where allowed; otherwise up to it.
        if set(libc::SO_RCVBUFFORCE) != 0 {
            set(libc::SO_RCVBUF);
        }
        let mut got: libc::c_int = 0;
        let mut len = std::mem::size_of::<libc::c_int>() as libc::socklen_t;
        // SAFETY: valid out-pointers of the sizes given.
        let rc = unsafe {
            libc::getsockopt(
                fd,
                libc::SOL_SOCKET,
                libc::SO_RCVBUF,
                (&mut got as *mut libc::c_int).cast(),
                &mut len,
            )
        };
        (rc == 0).then_some(got.max(0) as u64)
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    pub fn size(_socket: &std::net::UdpSocket, _wanted: i32) -> Option<u64> {
        None
    }
}
