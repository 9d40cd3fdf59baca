//! The animated link of a run: the hub and the deflected beam frame by frame, a slider,
//! and traces with a cursor.

use crate::motion::{LinkMotion, spread};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

/// Most animation frames (25 per second of the run, at most this many).
const MAX_FRAMES: usize = 500;
/// Points of the trace panels.
const TRACE_POINTS: usize = 1000;

fn json_array(v: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = v
        .into_iter()
        .map(|x| {
            if x.is_finite() {
                format!("{x:.6e}")
            } else {
                "0".into()
            }
        })
        .collect();
    format!("[{}]", items.join(","))
}

/// The animation of the link for a run: the hub turning by `theta`, the beam drawn with
/// its deflection `w(x, t) = sum phi_i(x) q_i(t)` (exaggerated, factor on screen), play,
/// pause, a time slider, and `theta(t)` and torque traces with a cursor.
pub fn animation(scenario: &Scenario, traj: &Trajectory) -> String {
    let duration = traj.t.last().copied().unwrap_or(0.0);
    let n = ((duration * 25.0) as usize + 1).clamp(2, MAX_FRAMES);
    let motion = LinkMotion::of(scenario, traj, traj.len(), n);
    let (length, exaggeration) = (motion.length_m, motion.exaggeration);
    let (xs, frames, w) = (&motion.x, &motion.samples, &motion.w);
    let trace = spread(traj.len(), TRACE_POINTS);
    let data = format!(
        "{{\"length_m\":{length:.6e},\"exaggeration\":{exaggeration},\"theta_ref\":{:.6e},\
         \"x\":{},\"t\":{},\"theta\":{},\"w\":[{}],\
         \"trace\":{{\"t\":{},\"theta\":{},\"u\":{},\"u_label\":\"{}\"}}}}",
        scenario.reference.theta_rad,
        json_array(xs.iter().copied()),
        json_array(frames.iter().map(|&k| traj.t[k])),
        json_array(frames.iter().map(|&k| traj.state(k)[0])),
        w.iter()
            .map(|f| json_array(f.iter().copied()))
            .collect::<Vec<_>>()
            .join(","),
        json_array(trace.iter().map(|&k| traj.t[k])),
        json_array(trace.iter().map(|&k| traj.state(k)[0])),
        json_array(trace.iter().map(|&k| traj.u[k])),
        // The input's axis in its unit: a torque, or a motor's voltage.
        if scenario.input_unit() == "V" {
            "u (V)"
        } else {
            "\u{3c4} (N m)"
        },
    );
    format!(
        "<div class=\"animation\">\n\
         <svg id=\"link\" viewBox=\"-1.25 -1.25 2.5 2.5\" role=\"img\" aria-label=\"the flexible link\">\
         <circle cx=\"0\" cy=\"0\" r=\"1.12\" class=\"ring\"/>\
         <line id=\"ref\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\" class=\"ref\"/>\
         <line id=\"rigid\" x1=\"0\" y1=\"0\" x2=\"1\" y2=\"0\" class=\"rigid\"/>\
         <polyline id=\"beam\" points=\"0,0 1,0\" class=\"beam\"/>\
         <circle id=\"tip\" cx=\"1\" cy=\"0\" r=\"0.035\" class=\"tipdot\"/>\
         <circle cx=\"0\" cy=\"0\" r=\"0.08\" class=\"hub\"/></svg>\n\
         <div class=\"side\">\
         <p class=\"readout\"><span id=\"time\">t = 0.000 s</span> · <span id=\"angle\"></span></p>\
         <p class=\"note\">beam deflection drawn <b id=\"exaggeration\"></b> (dashed: the rigid link; \
         grey: θ_ref)</p>\
         <p><button id=\"play\" type=\"button\">play</button> \
         <input id=\"slider\" type=\"range\" min=\"0\" max=\"{max}\" value=\"0\" step=\"1\" \
         aria-label=\"time\"></p>\
         <svg id=\"trace-theta\" class=\"trace\" viewBox=\"0 0 400 120\"></svg>\
         <svg id=\"trace-u\" class=\"trace\" viewBox=\"0 0 400 120\"></svg>\
         </div></div>\n\
         <script type=\"application/json\" id=\"animation-data\">{data}</script>",
        max = frames.len() - 1,
    )
}
