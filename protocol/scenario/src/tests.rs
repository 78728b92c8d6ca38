use super::*;
use coverage::{Actuator, ActuatorModel};
use proptest::prelude::*;

/// The default scenario with one line replaced (`key = value` inside `[section]`).
fn with(section: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut current = String::new();
    let mut done = false;
    for line in DEFAULT_TOML.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            let end = trimmed.find(']').expect("a section header");
            current = trimmed[..end].trim_matches('[').to_string();
        }
        if current == section && trimmed.starts_with(&format!("{key} ")) && !done {
            out.push_str(&format!("{key} = {value}\n"));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(done, "no key {key} in [{section}]");
    out
}

fn rejects(text: &str) -> ScenarioError {
    Scenario::from_toml(text).expect_err("must be rejected")
}

#[test]
fn the_default_is_the_papers_section_iv() {
    let s = Scenario::default();
    assert_eq!(s.domain.size, [100.0, 100.0]);
    assert_eq!(s.team.robots, 4);
    assert_eq!(s.coverage.target, 100.0);
    assert_eq!(s.team.comm_radius, 20.0);
    assert_eq!(s.strategy.hierarchical.beta, 0.5);
    assert_eq!(s.strategy.nearest.beta, 0.1);
    let ActuatorModel::Polynomial(a) = s.actuator.model;
    assert_eq!(
        (a.max_action, a.full_action_fraction, a.range),
        (5.0, 0.5, 10.0)
    );
    assert_eq!(s.build_domain().hierarchy().levels(), 3);
    assert_eq!(s.r_max(&s.build_domain()), s.size().norm() / 2.0);
}

/// The scenario files the docs give commands for load, and say what they claim.
#[test]
fn the_docs_scenarios_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/benchmarks");
    let floor = Scenario::load(Some(&dir.join("floor.toml"))).unwrap();
    assert_eq!(floor.domain.resolution, 10.0);
    assert_eq!(floor.coverage.target, 1_000_000.0);
    let rest = Scenario {
        domain: Scenario::default().domain,
        coverage: Scenario::default().coverage,
        ..floor.clone()
    };
    assert_eq!(rest, Scenario::default(), "otherwise the paper's setup");
}

#[test]
fn serialising_round_trips() {
    let s = Scenario::default();
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
}

#[test]
fn bad_values_are_rejected_naming_the_field() {
    let cases = [
        ("domain", "size", "[-100.0, 100.0]", "domain.size[0]"),
        ("domain", "size", "[100.0, 0.0]", "domain.size[1]"),
        ("domain", "resolution", "nan", "domain.resolution"),
        ("domain", "resolution", "0.0001", "domain.resolution"),
        ("coverage", "target", "0.0", "coverage.target"),
        ("coverage", "priority", "1.5", "coverage.priority"),
        ("coverage", "covered_lack", "1.0", "coverage.covered_lack"),
        ("actuator", "range", "200.0", "actuator.range"),
        ("actuator", "range", "inf", "actuator.range"),
        ("actuator", "max_action", "-5.0", "actuator.max_action"),
        (
            "actuator",
            "full_action_fraction",
            "1.0",
            "actuator.full_action_fraction",
        ),
        ("team", "robots", "0", "team.robots"),
        ("team", "radius", "0.0", "team.radius"),
        ("team", "comm_radius", "-1.0", "team.comm_radius"),
        ("team", "max_speed", "nan", "team.max_speed"),
        (
            "strategy.hierarchical",
            "beta",
            "0.0",
            "strategy.hierarchical.beta",
        ),
        ("time", "dt", "0.0", "time.dt"),
        ("time", "substeps", "0", "time.substeps"),
        ("time", "max_time", "0.01", "time.max_time"),
        ("completion", "max_error", "-0.1", "completion.max_error"),
    ];
    for (section, key, value, field) in cases {
        let e = rejects(&with(section, key, value));
        assert_eq!(e.field, field, "{section}.{key} = {value}: {e}");
        assert!(e.to_string().starts_with(field));
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_rejected_with_their_name_and_line() {
    let text = DEFAULT_TOML.replace("radius = 0.5", "radius = 0.5\nradiuss = 1.0");
    let e = rejects(&text);
    assert!(e.message.contains("radiuss"), "{e}");
    assert!(e.field.starts_with("line "), "{e}");
    let e = rejects(&with("team", "robots", "\"four\""));
    assert!(e.to_string().contains("line"), "{e}");
    let e = rejects("[domain]\nsize = [1.0, 1.0]\nresolution = 0.1\n");
    assert!(e.message.contains("missing field"), "{e}");
    let e = rejects(&DEFAULT_TOML.replace("model = \"polynomial\"", "model = \"laser\""));
    assert!(e.message.contains("laser"), "{e}");
}

#[test]
fn starts_are_checked() {
    let e = rejects(&with(
        "team",
        "seed",
        "0\nstarts = [[10.0, 10.0], [20.0, 20.0]]",
    ));
    assert_eq!(e.field, "team.starts");
    let e = rejects(&with(
        "team",
        "seed",
        "0\nstarts = [[10.0, 10.0], [20.0, 20.0], [30.0, 30.0], [130.0, 3.0]]",
    ));
    assert_eq!(e.field, "team.starts[3]");
    let e = rejects(&with(
        "team",
        "seed",
        "0\nstarts = [[10.0, 10.0], [20.0, 20.0], [30.0, 30.0], [10.2, 10.0]]",
    ));
    assert_eq!(e.field, "team.starts[3]");
    let e = rejects(&with(
        "team",
        "seed",
        "0\noverrides = [{ id = 4, max_speed = 2.0 }]",
    ));
    assert_eq!(e.field, "team.overrides[0].id");
    let walled = format!("{DEFAULT_TOML}\n[[walls]]\nmin = [5.0, 5.0]\nmax = [15.0, 15.0]\n")
        .replace(
            "seed = 0 ",
            "starts = [[10.0, 10.0], [20.0, 20.0], [30.0, 30.0], [40.0, 40.0]]\nseed = 0 ",
        );
    let e = rejects(&walled);
    assert_eq!(e.field, "team.starts[0]", "{e}");
}

#[test]
fn random_starts_are_seeded_free_and_apart() {
    let mut s = Scenario::default();
    s.walls.push(Box2 {
        min: [0.0, 40.0],
        max: [60.0, 42.0],
    });
    s.team.robots = 50;
    let a = s.start_positions(7).unwrap();
    assert_eq!(a, s.start_positions(7).unwrap());
    assert_ne!(a, s.start_positions(8).unwrap());
    for (i, p) in a.iter().enumerate() {
        assert!(s.start_is_free(*p));
        for q in &a[..i] {
            assert!((p - q).norm() >= 1.0);
        }
    }
}

#[test]
fn regions_and_overrides_shape_the_maps_and_the_team() {
    let text = with(
        "coverage",
        "priority",
        "1.0\ntarget_regions = [{ min = [0.0, 0.0], max = [50.0, 100.0], value = 150.0 }]\n\
         priority_regions = [{ min = [0.0, 0.0], max = [100.0, 50.0], value = 0.5 }]",
    );
    let text = text.replace(
        "seed = 0 ",
        "overrides = [{ id = 2, max_speed = 0.5, range = 5.0 }]\nseed = 0 ",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let d = s.build_domain();
    let g = d.grid();
    assert_eq!(d.target(g.index(10, 70)), 150.0);
    assert_eq!(d.target(g.index(70, 70)), 100.0);
    assert_eq!(d.priority(g.index(70, 10)), 0.5);
    assert_eq!(d.priority(g.index(70, 70)), 1.0);
    assert_eq!(s.agent_params(2, &d).gains.max_speed, 0.5);
    assert_eq!(s.agent_params(1, &d).gains.max_speed, 1.0);
    assert_eq!(s.actuator_of(2).range(), 5.0);
    assert_eq!(d.hierarchy().levels(), 4, "J from the smallest range (20)");
}

proptest! {
    /// Arbitrary text and arbitrary numbers in the default's fields never panic.
    #[test]
    fn parsing_never_panics(text in ".{0,400}") {
        let _ = Scenario::from_toml(&text);
    }

    #[test]
    fn any_number_in_any_field_is_accepted_or_named(
        which in 0usize..12,
        value in prop_oneof![any::<f64>(), Just(f64::NAN), Just(f64::INFINITY), -1e6f64..1e6],
    ) {
        let fields = [
            ("domain", "resolution"), ("coverage", "target"), ("coverage", "priority"),
            ("coverage", "covered_lack"), ("actuator", "max_action"), ("actuator", "range"),
            ("actuator", "full_action_fraction"), ("team", "radius"), ("team", "max_speed"),
            ("team", "comm_radius"), ("time", "dt"), ("time", "max_time"),
        ];
        let (section, key) = fields[which];
        let literal = if value.is_nan() { "nan".to_string() }
            else if value.is_infinite() { if value > 0.0 { "inf".into() } else { "-inf".into() } }
            else { format!("{value:?}") };
        match Scenario::from_toml(&with(section, key, &literal)) {
            Ok(s) => prop_assert!(s.validate().is_ok()),
            // The field changed, or one checked against it (dt against max_time, the
            // resolution against the actuator range, ...), or a parse error's line.
            Err(e) => {
                let named = fields.iter().any(|(s, k)| e.field == format!("{s}.{k}"));
                prop_assert!(named || e.field.starts_with("line"), "{}", e);
                prop_assert!(!e.message.is_empty());
            }
        }
    }
}

/// Values each valid alone but meaningless together are refused, naming the field.
#[test]
fn meaningless_scenarios_are_refused() {
    let e = rejects(&with("team", "max_speed", "1e300"));
    assert_eq!(e.field, "team.max_speed");
    assert!(e.message.contains("farther than the domain"), "{e}");
    // 100 / 0.2 = 500 a tick is the limit of the 100 x 100 square.
    assert!(Scenario::from_toml(&with("team", "max_speed", "500.0")).is_ok());
    assert!(Scenario::from_toml(&with("team", "max_speed", "500.1")).is_err());

    let e = rejects(&with("coverage", "target", "1e308"));
    assert_eq!(e.field, "coverage.target");
    assert!(e.message.contains("f32"), "{e}");
    // α_M dt 2^22 = 5 x 0.2 x 4194304.
    assert!(Scenario::from_toml(&with("coverage", "target", "4194304.0")).is_ok());
    assert!(Scenario::from_toml(&with("coverage", "target", "4194305.0")).is_err());

    let twice = with(
        "team",
        "comm_radius",
        "20.0\noverrides = [{ id = 1, max_speed = 0.8 }, { id = 1, range = 8.0 }]",
    );
    let e = rejects(&twice);
    assert_eq!(e.field, "team.overrides[1].id");
    assert!(e.message.contains("overridden twice"), "{e}");

    let walled = format!("{DEFAULT_TOML}\n[[walls]]\nmin = [0.0, 0.0]\nmax = [100.0, 100.0]\n");
    let e = rejects(&walled);
    assert_eq!(e.field, "walls");
    assert!(e.message.contains("no free place"), "{e}");
}

fn with_walls(walls: &[[f64; 4]]) -> String {
    let mut text = DEFAULT_TOML.to_string();
    for w in walls {
        text += &format!(
            "\n[[walls]]\nmin = [{}, {}]\nmax = [{}, {}]\n",
            w[0], w[1], w[2], w[3]
        );
    }
    text
}

#[test]
fn bad_walls_are_refused_naming_what_is_wrong() {
    let e = rejects(&with_walls(&[[90.0, 10.0, 120.0, 20.0]]));
    assert_eq!(e.field, "walls[0]");
    assert!(e.message.contains("outside the domain"), "{e}");
    let e = rejects(&with_walls(&[[10.0, 10.0, 5.0, 20.0]]));
    assert_eq!(e.field, "walls[0]", "{e}");
    // A room with no door: walls round [60, 80] x [60, 80].
    let e = rejects(&with_walls(&[
        [58.0, 58.0, 82.0, 60.0],
        [58.0, 80.0, 82.0, 82.0],
        [58.0, 60.0, 60.0, 80.0],
        [80.0, 60.0, 82.0, 80.0],
    ]));
    assert_eq!(e.field, "walls");
    assert!(
        e.message.contains("400 cells in [60, 80] x [60, 80]"),
        "names the room: {e}"
    );
    // A door narrower than a robot (0.8 < 2 x 0.5) is no door.
    let e = rejects(&with_walls(&[
        [58.0, 58.0, 82.0, 60.0],
        [58.0, 80.0, 82.0, 82.0],
        [58.0, 60.0, 60.0, 80.0],
        [80.0, 60.0, 82.0, 70.0],
        [80.0, 70.8, 82.0, 80.0],
    ]));
    assert_eq!(e.field, "walls", "{e}");
    // With a door 4 wide the room can be reached.
    assert!(
        Scenario::from_toml(&with_walls(&[
            [58.0, 58.0, 82.0, 60.0],
            [58.0, 80.0, 82.0, 82.0],
            [58.0, 60.0, 60.0, 80.0],
            [80.0, 60.0, 82.0, 70.0],
            [80.0, 74.0, 82.0, 80.0],
        ]))
        .is_ok()
    );
    // A fixed start inside a wall.
    let e = rejects(&with_walls(&[[5.0, 5.0, 15.0, 15.0]]).replace(
        "seed = 0 ",
        "starts = [[10.0, 10.0], [20.0, 20.0], [30.0, 30.0], [40.0, 40.0]]\nseed = 0 ",
    ));
    assert_eq!(e.field, "team.starts[0]", "{e}");
}

#[test]
fn line_of_sight_defaults_to_on_with_walls_and_can_be_turned_off() {
    let open = Scenario::default();
    assert!(!open.line_of_sight());
    let walled = Scenario::from_toml(&with_walls(&[[40.0, 0.0, 42.0, 60.0]])).unwrap();
    assert!(walled.line_of_sight());
    assert!(walled.build_domain().free_space().line_of_sight());
    let off = with_walls(&[[40.0, 0.0, 42.0, 60.0]])
        .replace("range = 10.0 ", "line_of_sight = false\nrange = 10.0 ");
    let off = Scenario::from_toml(&off).unwrap();
    assert!(!off.line_of_sight() && !off.build_domain().free_space().line_of_sight());
    assert_eq!(
        Scenario::from_toml(&off.to_toml()).unwrap(),
        off,
        "round trip"
    );
    // A typo in the actuator table is still refused.
    assert!(Scenario::from_toml(&DEFAULT_TOML.replace("range = 10.0 ", "rang = 10.0 ")).is_err());
    // r_max among walls: half the geodesic diameter, longer than the diagonal here.
    let d = walled.build_domain();
    let diameter = d.free_space().diameter().unwrap();
    assert!(diameter > open.size().norm(), "{diameter}");
    assert_eq!(walled.r_max(&d), diameter / 2.0);
}

/// The shipped scenarios (`scenarios/` at the top of the repository) load, have walls,
/// and say what their headers claim.
#[test]
fn the_shipped_scenarios_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["maps", "maze.toml", "office.toml", "two_rooms.toml"]
    );
    for name in &names[1..] {
        let s = Scenario::load(Some(&dir.join(name))).unwrap();
        assert!(!s.walls.is_empty() && s.line_of_sight(), "{name}");
    }
    // The benchmark's maps, each with its scenario: the free cells their README gives,
    // and a robot of radius 0.5 passes every passage (validation refuses a region no robot
    // can reach).
    for (name, free, cell) in [
        ("room-32-32-4", 682, 3.0),
        ("maze-32-32-4", 790, 3.0),
        ("maze-32-32-2", 666, 3.0),
        ("random-32-32-20", 819, 3.0),
        ("warehouse-10-20-10-2-1", 5699, 2.0),
    ] {
        let s = Scenario::load(Some(&dir.join("maps").join(format!("{name}.toml")))).unwrap();
        let source = s.domain.source.clone().unwrap();
        assert!(
            source.contains(&format!("cells of {cell}, {free} free")),
            "{source}"
        );
        assert!(
            !source.contains("pockets"),
            "{name}: nothing to fill: {source}"
        );
        assert_eq!(s.team.radius, 0.5);
    }
    let office = Scenario::load(Some(&dir.join("office.toml"))).unwrap();
    let ActuatorModel::Polynomial(a) = office.actuator.model;
    let doors = [(20.0, 28.0), (72.0, 80.0)];
    assert!(
        doors.iter().all(|(lo, hi)| hi - lo <= a.range),
        "doors no wider than R"
    );
}

#[test]
fn the_lack_source_is_one_string_or_one_per_term() {
    use coverage::{LackSource, LackSources};
    let one = Scenario::from_toml(&with("coverage", "lack_source", "\"own\"")).unwrap();
    assert_eq!(one.coverage.lack_source, LackSources::all(LackSource::Own));
    let text = with(
        "coverage",
        "lack_source",
        "{ gradient = \"own\", objective = \"memory\" }",
    );
    let per_term = Scenario::from_toml(&text).unwrap();
    let expected = LackSources {
        gradient: LackSource::Own,
        local_error: LackSource::Memory,
        objective: LackSource::Memory,
    };
    assert_eq!(
        per_term.coverage.lack_source, expected,
        "a missing key is memory"
    );
    assert_eq!(
        per_term
            .agent_params(0, &per_term.build_domain())
            .lack_source,
        expected
    );
    // Written back: a table when the terms differ, one string when they agree.
    assert_eq!(Scenario::from_toml(&per_term.to_toml()).unwrap(), per_term);
    assert!(one.to_toml().contains("lack_source = \"own\""));
    let same = with(
        "coverage",
        "lack_source",
        "{ gradient = \"own\", local_error = \"own\", objective = \"own\" }",
    );
    assert_eq!(Scenario::from_toml(&same).unwrap().digest(), one.digest());
    for bad in [
        "{ gradient = \"mine\" }",
        "{ gradeint = \"own\" }",
        "\"both\"",
        "3",
    ] {
        let e = rejects(&with("coverage", "lack_source", bad));
        assert!(e.field.starts_with("line "), "{bad}: {e}");
    }
    let e = rejects(&with("coverage", "lack_source", "{ gradeint = \"own\" }"));
    assert!(e.message.contains("gradeint"), "names the key: {e}");
}

#[test]
fn the_gain_form_and_the_nearest_choice_are_options_left_out_when_default() {
    use coverage::{GlobalGain, Reselect};
    let d = Scenario::default();
    assert_eq!(d.strategy.global_gain, GlobalGain::Tanh);
    assert_eq!(d.strategy.nearest.reselect, Reselect::WhenCovered);
    assert!(!d.to_toml().contains("global_gain") && !d.to_toml().contains("reselect"));
    let s = Scenario::from_toml(&with(
        "strategy",
        "kind",
        "\"nearest\"\nglobal_gain = \"step\"",
    ))
    .unwrap();
    assert_eq!(s.strategy.global_gain, GlobalGain::Step);
    assert_eq!(
        s.agent_params(0, &s.build_domain()).gains.global_gain,
        GlobalGain::Step
    );
    let s = Scenario::from_toml(&with(
        "strategy.nearest",
        "beta",
        "0.1\nreselect = \"every_tick\"",
    ))
    .unwrap();
    assert_eq!(
        s.agent_params(0, &s.build_domain()).nearest_reselect,
        Reselect::EveryTick
    );
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    let e = rejects(&with(
        "strategy",
        "kind",
        "\"nearest\"\nglobal_gain = \"cubic\"",
    ));
    assert!(
        e.message.contains("cubic") || e.message.contains("variant"),
        "{e}"
    );
}

#[test]
fn settings_put_dotted_keys_into_a_scenario() {
    use coverage::{LackSource, Meeting};
    let base = Scenario::default();
    let set: toml::Table = toml::from_str(
        "strategy.r_max = 70.71\nteam.meeting = \"on_entry\"\n\
         \"coverage.lack_source\" = { gradient = \"own\" }\n",
    )
    .unwrap();
    let s = base.with_settings(&set).unwrap();
    assert_eq!(s.strategy.r_max, Some(RMax::Length(70.71)));
    assert_eq!(s.team.meeting, Meeting::OnEntry);
    assert_eq!(s.coverage.lack_source.gradient, LackSource::Own);
    assert_eq!(s.coverage.lack_source.objective, LackSource::Memory);
    let rest = Scenario {
        strategy: base.strategy.clone(),
        team: base.team.clone(),
        coverage: base.coverage.clone(),
        ..s.clone()
    };
    assert_eq!(rest, base, "nothing else changes");
    assert_eq!(base.with_settings(&toml::Table::new()).unwrap(), base);
    // Into a table key by key: the rest of the table stays.
    let set: toml::Table =
        toml::from_str("strategy = { conflict_exclusion = \"branch\" }").unwrap();
    let s = base.with_settings(&set).unwrap();
    assert_eq!(s.strategy.hierarchical, base.strategy.hierarchical);
    for (bad, names) in [
        ("strategy.rmax = 3.0", "rmax"),
        ("strategy.r_max = \"far\"", "strategy.r_max"),
        ("actuator.range = -1.0", "actuator.range"),
        ("coverage..target = 1.0", "coverage..target"),
    ] {
        let set: toml::Table = toml::from_str(bad).unwrap_or_else(|_| {
            let mut t = toml::Table::new();
            t.insert("coverage..target".into(), toml::Value::Float(1.0));
            t
        });
        let e = base.with_settings(&set).expect_err(bad);
        assert!(e.to_string().contains(names), "{bad}: {e}");
    }
}

#[test]
fn r_max_is_a_length_or_a_share_of_the_diameter() {
    for (value, expected) in [
        ("\"diameter\"", 100f64 * 2f64.sqrt()),
        ("\"half_diameter\"", 50.0 * 2f64.sqrt()),
        ("70", 70.0),
        ("70.5", 70.5),
    ] {
        let s = Scenario::from_toml(&with("strategy", "r_max", value)).unwrap();
        assert!(
            (s.r_max(&s.build_domain()) - expected).abs() < 1e-12,
            "{value}"
        );
        assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s, "{value}");
    }
    let e = rejects(&with("strategy", "r_max", "\"radius\""));
    assert!(e.message.contains("half_diameter"), "{e}");
    let e = rejects(&with("strategy", "r_max", "-3.0"));
    assert_eq!(e.field, "strategy.r_max");
}

#[test]
fn the_sweep_speed_margin_is_a_fraction_of_the_planned_speed() {
    let margin = |v: &str| format!("{DEFAULT_TOML}\n[strategy.sweep]\nspeed_margin = {v}\n");
    for bad in ["0.0", "1.5", "nan", "-0.5"] {
        let e = rejects(&margin(bad));
        assert_eq!(e.field, "strategy.sweep.speed_margin", "{bad}: {e}");
    }
    let s = Scenario::from_toml(&margin("0.8")).unwrap();
    assert_eq!(s.strategy.sweep.speed_margin, 0.8);
    let d = s.build_domain();
    assert_eq!(s.agent_params(0, &d).sweep.speed_margin, 0.8);
    assert_eq!(
        Scenario::default().strategy.sweep.speed_margin,
        coverage::SweepParams::DEFAULT_SPEED_MARGIN
    );
}

#[test]
fn the_exchange_is_the_papers_same_tick_unless_asked_and_a_bad_one_is_named() {
    use coverage::Exchange;
    let base = Scenario::default();
    assert_eq!(base.team.exchange, Exchange::SameTick);
    assert!(
        !base.to_toml().contains("exchange"),
        "the default is not written, so existing scenarios keep their digest"
    );
    let s = Scenario::from_toml(&with(
        "team",
        "meeting",
        "\"while_in_range\"\nexchange = \"next_tick\"",
    ))
    .unwrap();
    assert_eq!(s.team.exchange, Exchange::NextTick);
    assert_eq!(
        s.agent_params(1, &s.build_domain()).exchange,
        Exchange::NextTick
    );
    assert_eq!(Scenario::from_toml(&s.to_toml()).unwrap(), s);
    assert_ne!(s.digest(), base.digest());
    let e = rejects(&with(
        "team",
        "meeting",
        "\"while_in_range\"\nexchange = \"later\"",
    ));
    assert!(e.to_string().contains("later"), "{e}");
}

/// A region with no part in the domain is refused, as a wall outside is; one that reaches
/// past the edge is clipped, not refused.
#[test]
fn regions_outside_the_domain_are_refused() {
    let region = |min: [f64; 2], max: [f64; 2]| {
        with(
            "coverage",
            "target",
            &format!("100.0\ntarget_regions = [{{ min = {min:?}, max = {max:?}, value = 150.0 }}]"),
        )
    };
    let e = rejects(&region([200.0, 0.0], [300.0, 50.0]));
    assert_eq!(e.field, "coverage.target_regions[0]");
    assert!(e.message.contains("entirely outside the domain"), "{e}");
    assert!(Scenario::from_toml(&region([90.0, 0.0], [300.0, 50.0])).is_ok());
    let priority = with(
        "coverage",
        "priority",
        "1.0\npriority_regions = [{ min = [-50.0, -50.0], max = [-1.0, 10.0], value = 0.5 }]",
    );
    assert_eq!(rejects(&priority).field, "coverage.priority_regions[0]");
}

/// A long value quoted back in an error is cut, saying how much was left out.
#[test]
fn long_values_are_cut_in_errors() {
    let huge = "x".repeat(5 << 20);
    let e = rejects(&with("coverage", "target", &format!("\"{huge}\"")));
    let text = e.to_string();
    assert!(text.len() < 1000, "{} bytes", text.len());
    assert!(text.contains("bytes not shown"), "{}", &text[..200]);
    assert!(
        text.ends_with("expected f64"),
        "what was expected stays: {text}"
    );
}

/// A scenario reads its walls from a benchmark grid map beside it: the size follows from
/// the map and its cell (or, given, must be the map's), blocked cells become the walls, a
/// pocket no robot can reach is filled and said, and the scenario written back holds the
/// walls themselves (its children need no map file).
#[test]
fn a_grid_map_gives_the_domain_and_its_walls() {
    let dir = std::env::temp_dir().join(format!("scenario-map-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    // 12 x 8 cells of 5 m: a wall across with a door, and a closed pocket top right.
    let rows = [
        "........@.@.",
        "........@@@.",
        "............",
        "............",
        "@@@@@.@@@@@@",
        "............",
        "............",
        "............",
    ];
    let map = format!(
        "type octile\nheight 8\nwidth 12\nmap\n{}\n",
        rows.join("\n")
    );
    std::fs::write(dir.join("maps/small.map"), map).unwrap();
    let scenario = |size_line: &str| {
        DEFAULT_TOML.replace(
            "size = [100.0, 100.0]",
            &format!("{size_line}map = {{ file = \"maps/small.map\", cell = 5.0 }}"),
        )
    };
    let s = Scenario::from_toml_in(&scenario(""), Some(&dir)).unwrap();
    assert_eq!(s.domain.size, [60.0, 40.0]);
    assert!(s.domain.map.is_none());
    let source = s.domain.source.clone().unwrap();
    assert!(source.contains("12 x 8 cells of 5, 79 free"), "{source}");
    assert!(
        source.contains("1 free pockets no robot can reach filled (1 cells"),
        "{source}"
    );
    // The wall row 4 from the top lies at y in [15, 20]; its door at x in [25, 30].
    assert!(
        s.walls
            .iter()
            .any(|w| w.min == [0.0, 15.0] && w.max == [25.0, 20.0])
    );
    assert!(
        s.walls
            .iter()
            .any(|w| w.min == [30.0, 15.0] && w.max == [60.0, 20.0])
    );
    // Written back, the walls are in it and no map is needed.
    let again = Scenario::from_toml(&s.to_toml()).unwrap();
    assert_eq!(again, s);
    // A size given must be the map's.
    assert!(Scenario::from_toml_in(&scenario("size = [60.0, 40.0]\n"), Some(&dir)).is_ok());
    let e = Scenario::from_toml_in(&scenario("size = [50.0, 40.0]\n"), Some(&dir)).unwrap_err();
    assert_eq!(e.field, "domain.size");
    // Without the file's folder there is no map to read; a bad map names its line.
    assert_eq!(
        Scenario::from_toml(&scenario("")).unwrap_err().field,
        "domain.map"
    );
    std::fs::write(
        dir.join("maps/small.map"),
        "type octile\nheight 1\nwidth 2\nmap\n.%\n",
    )
    .unwrap();
    let e = Scenario::from_toml_in(&scenario(""), Some(&dir)).unwrap_err();
    assert!(e.message.contains("line 5, column 2"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The default scenario's robots are the paper's (`AgentParams::paper`, used by the
/// benchmarks, tests and examples that build agents without a scenario).
#[test]
fn the_default_scenarios_robots_are_the_papers() {
    let s = Scenario::default();
    let d = s.build_domain();
    for id in 0..s.team.robots {
        assert_eq!(
            s.agent_params(id, &d),
            coverage::AgentParams::paper(s.size()),
            "robot {id}"
        );
    }
}
