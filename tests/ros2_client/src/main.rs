//! lagr-ros2-probe: look at a ROS 2 graph on Zenoh the way a ROS 2 node does, through hiroz.
//!
//! Usage: lagr-ros2-probe --connect ENDPOINT [--domain N] COMMAND ...
//!   topics SECONDS NAME...            print "name<TAB>type" of every topic once all NAMEs are listed
//!   echo TOPIC KIND COUNT SECONDS     receive COUNT messages of KIND (odom|map|plan|image|camera_info), one
//!                                     line each
//!   attachments TOPIC COUNT SECONDS   the rmw_zenoh attachments of COUNT odometry samples, read by hiroz
//!   goal TOPIC X Y FRAME SECONDS      publish a geometry_msgs/PoseStamped once a subscriber is matched
//!   teleop TOPIC VX WZ SECONDS        publish a geometry_msgs/Twist at 10 Hz for SECONDS once a subscriber is matched
//!   near TOPIC X Y RADIUS SECONDS     wait until an odometry on TOPIC is within RADIUS of (X, Y)
//! Exit status 0 on success, 1 when the wait ran out, 2 on a usage error.

use std::time::{Duration, Instant};

use hiroz::{Builder, context::ZContextBuilder};
use zenoh_buffers::buffer::{Buffer, SplitBuffer};
use hiroz_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Twist, Vector3};
use hiroz_msgs::nav_msgs::{OccupancyGrid, Odometry, Path};
use hiroz_msgs::sensor_msgs::{CameraInfo, Image};
use hiroz_msgs::std_msgs::Header;

fn usage(why: &str) -> ! {
    eprintln!("lagr-ros2-probe: {why}");
    eprintln!("usage: lagr-ros2-probe --connect ENDPOINT [--domain N] (topics SECONDS NAME... | echo TOPIC KIND COUNT SECONDS | attachments TOPIC COUNT SECONDS | goal TOPIC X Y FRAME SECONDS | teleop TOPIC VX WZ SECONDS | near TOPIC X Y RADIUS SECONDS)");
    std::process::exit(2)
}

fn number<T: std::str::FromStr>(text: Option<&String>, what: &str) -> T {
    text.and_then(|t| t.parse().ok()).unwrap_or_else(|| usage(&format!("{what}: a number is needed")))
}

/// Receive COUNT messages on SUB before DEADLINE, printing LINE of each; the exit status.
macro_rules! echo {
    ($sub:expr, $count:expr, $deadline:expr, $line:expr) => {{
        let sub = $sub;
        let mut seen = 0;
        loop {
            if seen >= $count { break 0; }
            let left = $deadline.saturating_duration_since(Instant::now());
            if left.is_zero() { break 1; }
            if let Ok(message) = sub.recv_timeout(left.min(Duration::from_millis(200))) {
                println!("{}", $line(&message));
                seen += 1;
            }
        }
    }};
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut endpoints = Vec::new();
    let mut domain = 0usize;
    let mut rest = args.as_slice();
    loop {
        match rest {
            [flag, value, tail @ ..] if flag == "--connect" => { endpoints.push(value.clone()); rest = tail; }
            [flag, value, tail @ ..] if flag == "--domain" => { domain = number(Some(value), "--domain"); rest = tail; }
            _ => break,
        }
    }
    if endpoints.is_empty() { usage("--connect ENDPOINT is needed"); }
    let ctx = ZContextBuilder::default()
        .with_domain_id(domain)
        .with_mode("client")
        .with_connect_endpoints(endpoints)
        .disable_multicast_scouting()
        .build()
        .unwrap_or_else(|e| { eprintln!("lagr-ros2-probe: cannot open the ROS 2 context: {e}"); std::process::exit(1) });
    let node = ctx.create_node("lagr_ros2_probe").build().expect("node");
    let code = match rest {
        [cmd, seconds, names @ ..] if cmd == "topics" => {
            let deadline = Instant::now() + Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
            loop {
                let listed = node.graph().get_topic_names_and_types();
                let all = names.iter().all(|n| listed.iter().any(|(name, _)| name == n));
                if all || Instant::now() > deadline {
                    for (name, type_name) in &listed { println!("{name}\t{type_name}"); }
                    break if all { 0 } else { 1 };
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
        [cmd, topic, kind, count, seconds] if cmd == "echo" => {
            let count: usize = number(Some(count), "COUNT");
            let deadline = Instant::now() + Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
            match kind.as_str() {
                "odom" => echo!(node.create_sub::<Odometry>(topic).build().expect("sub"), count, deadline, |m: &Odometry| {
                    let p = &m.pose.pose.position;
                    format!("frame={} child={} x={:.3} y={:.3} vx={:.3} stamp={}.{:09}", m.header.frame_id,
                            m.child_frame_id, p.x, p.y, m.twist.twist.linear.x, m.header.stamp.sec, m.header.stamp.nanosec)
                }),
                "map" => echo!(node.create_sub::<OccupancyGrid>(topic).build().expect("sub"), count, deadline, |m: &OccupancyGrid| {
                    let occupied = m.data.iter().filter(|&&v| v > 50).count();
                    format!("frame={} width={} height={} resolution={:.3} origin_x={:.3} origin_y={:.3} cells={} occupied={}",
                            m.header.frame_id, m.info.width, m.info.height, m.info.resolution,
                            m.info.origin.position.x, m.info.origin.position.y, m.data.len(), occupied)
                }),
                "plan" => echo!(node.create_sub::<Path>(topic).build().expect("sub"), count, deadline, |m: &Path| {
                    let last = m.poses.last().map(|p| (p.pose.position.x, p.pose.position.y)).unwrap_or((f64::NAN, f64::NAN));
                    format!("frame={} poses={} last_x={:.3} last_y={:.3}", m.header.frame_id, m.poses.len(), last.0, last.1)
                }),
                "image" => echo!(node.create_sub::<Image>(topic).build().expect("sub"), count, deadline, |m: &Image| {
                    let sum: u64 = m.data.contiguous().iter().map(|&b| b as u64).sum();
                    format!("frame={} width={} height={} encoding={} step={} bytes={} sum={}", m.header.frame_id,
                            m.width, m.height, m.encoding, m.step, m.data.len(), sum)
                }),
                "camera_info" => echo!(node.create_sub::<CameraInfo>(topic).build().expect("sub"), count, deadline, |m: &CameraInfo| {
                    format!("frame={} width={} height={} fx={:.3} model={}", m.header.frame_id, m.width, m.height, m.k[0],
                            m.distortion_model)
                }),
                other => usage(&format!("unknown KIND {other:?} (odom, map, plan, image or camera_info)")),
            }
        }
        [cmd, topic, count, seconds] if cmd == "attachments" => {
            let count: usize = number(Some(count), "COUNT");
            let deadline = Instant::now() + Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
            let sub = node.create_sub::<Odometry>(topic).build().expect("sub");
            let mut seen = 0;
            loop {
                if seen >= count { break 0; }
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() { break 1; }
                if let Ok(sample) = sub.recv_serialized_timeout(left.min(Duration::from_millis(200))) {
                    match sample.attachment().map(hiroz::attachment::Attachment::try_from) {
                        Some(Ok(a)) => {
                            let gid: String = a.source_gid.iter().map(|b| format!("{b:02x}")).collect();
                            println!("sequence={} source_time_ns={} gid={gid}", a.sequence_number, a.source_timestamp);
                        }
                        Some(Err(e)) => println!("bad attachment: {e}"),
                        None => println!("no attachment"),
                    }
                    seen += 1;
                }
            }
        }
        [cmd, topic, x, y, frame, seconds] if cmd == "goal" => {
            let publisher = node.create_pub::<PoseStamped>(topic).build().expect("pub");
            let wait = Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
            if !publisher.wait_for_subscription(1, wait).await {
                eprintln!("lagr-ros2-probe: no subscriber of {topic} within {seconds} s");
                1
            } else {
                let goal = PoseStamped {
                    header: Header { frame_id: frame.clone(), ..Default::default() },
                    pose: Pose {
                        position: Point { x: number(Some(x), "X"), y: number(Some(y), "Y"), z: 0.0 },
                        orientation: Quaternion { w: 1.0, ..Default::default() },
                    },
                };
                publisher.publish(&goal).expect("publish");
                println!("sent {topic} x={} y={} frame={frame}", goal.pose.position.x, goal.pose.position.y);
                0
            }
        }
        [cmd, topic, vx, wz, seconds] if cmd == "teleop" => {
            let publisher = node.create_pub::<Twist>(topic).build().expect("pub");
            if !publisher.wait_for_subscription(1, Duration::from_secs(20)).await {
                eprintln!("lagr-ros2-probe: no subscriber of {topic} within 20 s");
                1
            } else {
                let twist = Twist {
                    linear: Vector3 { x: number(Some(vx), "VX"), ..Default::default() },
                    angular: Vector3 { z: number(Some(wz), "WZ"), ..Default::default() },
                };
                let end = Instant::now() + Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
                let mut sent = 0;
                while Instant::now() < end {
                    publisher.publish(&twist).expect("publish");
                    sent += 1;
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
                println!("sent {sent} twists on {topic}");
                0
            }
        }
        [cmd, topic, x, y, radius, seconds] if cmd == "near" => {
            let (x, y, radius): (f64, f64, f64) = (number(Some(x), "X"), number(Some(y), "Y"), number(Some(radius), "RADIUS"));
            let deadline = Instant::now() + Duration::from_secs_f64(number(Some(seconds), "SECONDS"));
            let sub = node.create_sub::<Odometry>(topic).build().expect("sub");
            let mut last = (f64::NAN, f64::NAN);
            loop {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    println!("not near: last x={:.3} y={:.3}", last.0, last.1);
                    break 1;
                }
                if let Ok(m) = sub.recv_timeout(left.min(Duration::from_millis(200))) {
                    let p = &m.pose.pose.position;
                    last = (p.x, p.y);
                    if ((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt() <= radius {
                        println!("near x={:.3} y={:.3}", p.x, p.y);
                        break 0;
                    }
                }
            }
        }
        _ => usage("unknown command"),
    };
    // let Zenoh flush what was published before the session closes
    tokio::time::sleep(Duration::from_millis(300)).await;
    std::process::exit(code)
}

