//! The rig protocol's datagrams: what is accepted, what is rejected and counted, and
//! that encoding and decoding are each other's inverse.

use flexlink::control::Command;
use flexlink::rig::protocol::{
    COMMAND_BYTES, MAX_SEQ, Measurement, MeasurementDecoder, Rejection, Status, decode_command,
    encode_command, encode_end_answer, encode_measurement,
};
use proptest::prelude::*;

fn packet(seq: f64, t: f64, y: &[f64]) -> Vec<u8> {
    let mut buf = vec![0u8; 8 * (2 + y.len())];
    encode_measurement(seq, t, y, &mut buf).unwrap();
    buf
}

#[test]
fn samples_are_accepted_in_order_and_everything_else_is_counted() {
    let mut d = MeasurementDecoder::new(2).unwrap();
    let mut y = [0.0; 2];
    assert_eq!(
        d.decode(&packet(0.0, 0.0, &[0.1, -0.2]), &mut y),
        Ok(Measurement::Sample { seq: 0, t_s: 0.0 })
    );
    assert_eq!(y, [0.1, -0.2]);
    // The same sample again is a repeat: answered again, counted apart, not a rejection.
    assert_eq!(
        d.decode(&packet(0.0, 0.0, &[9.0, 9.0]), &mut y),
        Ok(Measurement::Repeat { seq: 0 })
    );
    assert_eq!((d.repeated, d.rejected.total()), (1, 0));
    assert_eq!(y, [0.1, -0.2], "a repeat does not overwrite the sample");
    assert!(matches!(
        d.decode(&packet(2.0, 0.002, &[0.1, -0.2]), &mut y),
        Ok(Measurement::Sample { seq: 2, .. })
    ));
    let before = y;
    let cases: [(Vec<u8>, Rejection); 8] = [
        (packet(1.0, 0.001, &[1.0]), Rejection::WrongLength),
        (packet(1.0, 0.001, &[1.0, 2.0, 3.0]), Rejection::WrongLength),
        (vec![0u8; 7], Rejection::WrongLength),
        (packet(1.0, f64::NAN, &[1.0, 2.0]), Rejection::NonFinite),
        (
            packet(1.0, 0.001, &[f64::INFINITY, 2.0]),
            Rejection::NonFinite,
        ),
        (packet(1.5, 0.001, &[1.0, 2.0]), Rejection::NonFinite),
        (packet(MAX_SEQ, 0.001, &[1.0, 2.0]), Rejection::NonFinite),
        (packet(1.0, 0.001, &[1.0, 2.0]), Rejection::Stale), // older than seq 2
    ];
    for (datagram, why) in &cases {
        assert_eq!(d.decode(datagram, &mut y), Err(*why));
        assert_eq!(y, before, "a rejected packet reaches nobody");
    }
    assert_eq!(d.rejected.wrong_length, 3);
    assert_eq!(d.rejected.non_finite, 4);
    assert_eq!(d.rejected.stale, 1);
    assert_eq!(d.rejected.total(), 8);
    // A gap is fine (a lost packet), and newer again accepted.
    assert!(matches!(
        d.decode(&packet(5.0, 0.005, &[1.0, 2.0]), &mut y),
        Ok(Measurement::Sample { seq: 5, .. })
    ));
    // The rig ends the experiment with a negative seq, whatever else the packet holds.
    assert_eq!(
        d.decode(&packet(-1.0, f64::NAN, &[0.0, 0.0]), &mut y),
        Ok(Measurement::End { seq: -1.0 })
    );
    assert!(MeasurementDecoder::new(0).is_none());
    assert!(MeasurementDecoder::new(65).is_none());
}

#[test]
fn a_command_packet_carries_the_command_parts_and_the_status() {
    let cmd = Command {
        u_nom: 1.25,
        u_ism: -0.5,
        s: 3e-3,
        ..Command::default()
    };
    let bytes = encode_command(42, &cmd, Status::Stopping);
    assert_eq!(bytes.len(), COMMAND_BYTES);
    let (seq, values, status) = decode_command(&bytes).unwrap();
    assert_eq!((seq, status), (42, Status::Stopping));
    assert_eq!(values, [0.75, 1.25, -0.5, 3e-3]);
    // The wire format is little-endian doubles, field by field.
    assert_eq!(&bytes[8..16], &0.75f64.to_le_bytes());
    assert!(decode_command(&bytes[..40]).is_none());
    let mut bad = bytes;
    bad[40..48].copy_from_slice(&7.0f64.to_le_bytes());
    assert!(decode_command(&bad).is_none(), "status 7 is no status");
}

#[test]
fn the_end_packet_is_answered_with_its_own_seq_and_status_stopped() {
    let bytes = encode_end_answer(-1.0);
    assert_eq!(&bytes[..8], &(-1.0f64).to_le_bytes());
    assert_eq!(&bytes[40..48], &2.0f64.to_le_bytes());
    let (_, values, status) = decode_command(&bytes).expect("a rig can read it");
    assert_eq!((values, status), ([0.0; 4], Status::Stopped));
}

proptest! {
    #[test]
    fn any_datagram_is_decoded_or_rejected_never_more(bytes in prop::collection::vec(any::<u8>(), 0..80)) {
        let mut d = MeasurementDecoder::new(3).unwrap();
        let mut y = [0.0; 3];
        match d.decode(&bytes, &mut y) {
            Ok(Measurement::Sample { .. }) => {
                prop_assert_eq!(bytes.len(), 40);
                prop_assert!(y.iter().all(|v| v.is_finite()));
            }
            Ok(Measurement::End { seq }) => {
                prop_assert_eq!(bytes.len(), 40);
                prop_assert!(seq < 0.0);
            }
            Ok(Measurement::Repeat { .. }) => prop_assert!(false, "nothing was accepted before"),
            Err(_) => prop_assert_eq!(d.rejected.total(), 1),
        }
    }

    #[test]
    fn a_measurement_round_trips(seq in 0u64..1 << 52, t in -1e6f64..1e6,
                                 y in prop::collection::vec(-1e300f64..1e300, 1..8)) {
        let mut d = MeasurementDecoder::new(y.len()).unwrap();
        let mut got = vec![0.0; y.len()];
        prop_assert_eq!(
            d.decode(&packet(seq as f64, t, &y), &mut got),
            Ok(Measurement::Sample { seq, t_s: t })
        );
        prop_assert_eq!(got, y);
    }
}
