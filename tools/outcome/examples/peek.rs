fn main() {
    let a: Vec<String> = std::env::args().collect();
    let t = outcome::Trace::load(std::path::Path::new(&a[1])).unwrap();
    for tr in &t.ticks {
        if tr.tick % 500 == 0 || (tr.tick > 12000 && tr.tick < 12030) {
            let s: Vec<String> = tr
                .robots
                .iter()
                .map(|r| {
                    format!(
                        "p=({:.2},{:.2}) v=({:.2},{:.2}) g=({:.2},{:.2}) obj={:?}",
                        r.position[0],
                        r.position[1],
                        r.velocity[0],
                        r.velocity[1],
                        r.global[0],
                        r.global[1],
                        r.objective.map(|o| [o[0].round(), o[1].round()])
                    )
                })
                .collect();
            println!("{} {}", tr.tick, s.join(" | "));
        }
    }
}
