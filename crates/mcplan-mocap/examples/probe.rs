//! Prints one contact point's height and speed per frame (a debugging aid):
//! `cargo run -p mcplan-mocap --example probe -- FILE MAPPING POINT [FIRST LAST]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err("usage: probe FILE MAPPING POINT [FIRST LAST]".into());
    }
    let mapping = match mcplan_mocap::MappingProfile::builtin(&args[2]) {
        Some(m) => m?,
        None => mcplan_mocap::MappingProfile::from_toml(&std::fs::read_to_string(&args[2])?)?,
    };
    let rec = mcplan_mocap::read_file(args[1].as_ref(), &mapping.read_options())?;
    let map = mapping.resolve(&rec)?;
    let c = map
        .contacts
        .iter()
        .position(|c| c.name == args[3])
        .ok_or("no such contact point")?;
    let first: usize = args.get(4).map_or(Ok(0), |s| s.parse())?;
    let last: usize = args.get(5).map_or(Ok(rec.frames() - 1), |s| s.parse())?;
    for f in first..=last.min(rec.frames() - 1) {
        let s = map.contact_sample(&rec, c, f);
        let speed = if f > 0 {
            match (s, map.contact_sample(&rec, c, f - 1)) {
                (Some(a), Some(b)) => (a.position - b.position).norm() / (rec.times[f] - rec.times[f - 1]),
                _ => f64::NAN,
            }
        } else {
            0.0
        };
        match s {
            Some(s) => println!(
                "{:5} {:8.3} {:8.3} {:8.3}  h {:7.3}  v {:6.2}",
                f + rec.first_frame,
                s.position.x,
                s.position.y,
                s.position.z,
                s.height,
                speed
            ),
            None => println!("{:5} missing", f + rec.first_frame),
        }
    }
    Ok(())
}
