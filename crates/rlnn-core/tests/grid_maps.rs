//! Occupancy-grid maps: a map_server YAML and a tiny hand-made image (P2, P5, PNG) read into the
//! arena and merged wall boxes, map_server's thresholds and `negate`, and every bad input refused
//! in one line naming its file.

use std::path::{Path, PathBuf};

use rlnn_core::Error;
use rlnn_core::env::{Action, Env, EnvConfig};
use rlnn_core::world::{Map, Obstacle, Pose2};

/// A temporary folder of this test process, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rlnn-grid-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// 6 x 4 cells, row 0 at the top: `#` occupied (0), `.` free (254), `?` unknown (205).
const ROWS: [&str; 4] = ["######", "#..?.#", "#....#", "######"];

fn grey(c: u8) -> u8 {
    match c {
        b'#' => 0,
        b'.' => 254,
        _ => 205,
    }
}

fn p2() -> Vec<u8> {
    let mut text = String::from("P2\n# a hand-made grid\n6 4\n255\n");
    for row in ROWS {
        let values: Vec<String> = row.bytes().map(|c| grey(c).to_string()).collect();
        text += &(values.join(" ") + "\n");
    }
    text.into_bytes()
}

fn p5() -> Vec<u8> {
    let mut bytes = b"P5\n6 4\n255\n".to_vec();
    for row in ROWS {
        bytes.extend(row.bytes().map(grey));
    }
    bytes
}

fn png() -> Vec<u8> {
    let pixels: Vec<u8> = ROWS.iter().flat_map(|r| r.bytes().map(grey)).collect();
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, 6, 4);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().unwrap();
    writer.write_image_data(&pixels).unwrap();
    writer.finish().unwrap();
    bytes
}

const YAML: &str = "image: grid.pgm\nresolution: 0.5\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// A map file `map.toml` beside `grid.yaml` (with `yaml`) and the image `image_name`.
fn grid_map(
    dir: &Scratch,
    image_name: &str,
    image: &[u8],
    yaml: &str,
    start: (f32, f32),
) -> PathBuf {
    dir.write(image_name, image);
    dir.write("grid.yaml", yaml.replace("grid.pgm", image_name).as_bytes());
    let toml = format!(
        "name = \"tiny\"\n[grid]\nyaml = \"grid.yaml\"\n[start]\nx = {}\ny = {}\ntheta = 0.0\n",
        start.0, start.1
    );
    dir.write("map.toml", toml.as_bytes())
}

/// Every wall cell's centre is in exactly one box, every free cell's in none.
fn assert_boxes_cover(map: &Map, first_wall: usize, rows: &[&str], resolution: f32) {
    let walls = &map.obstacles[first_wall..];
    let h = rows.len();
    for (r, row) in rows.iter().enumerate() {
        for (c, cell) in row.bytes().enumerate() {
            let (x, y) = (
                (c as f32 + 0.5) * resolution,
                ((h - 1 - r) as f32 + 0.5) * resolution,
            );
            let inside = walls.iter().filter(|o| box_covers(o, x, y)).count();
            let want = usize::from(cell != b'.');
            assert_eq!(inside, want, "cell row {r} col {c} ({})", cell as char);
        }
    }
}

#[test]
fn p2_p5_and_png_read_alike_into_the_arena_and_merged_walls() {
    let dir = Scratch::new("formats");
    let mut maps = Vec::new();
    for (name, bytes) in [("grid.pgm", p2()), ("grid5.pgm", p5()), ("grid.png", png())] {
        let path = grid_map(&dir, name, &bytes, YAML, (1.0, 1.0));
        let (map, info) = Map::load_with_grid(&path).unwrap();
        let info = info.expect("a grid map");
        assert_eq!((info.width, info.height, info.resolution), (6, 4, 0.5));
        assert_eq!(info.origin, [-1.0, -2.0, 0.0]);
        // 7 free cells of 0.25 m^2; the unknown cell is a wall.
        assert_eq!(info.free_cells, 7);
        assert!((info.free_area() - 1.75).abs() < 1e-6);
        assert_eq!((map.arena.width, map.arena.height), (3.0, 2.0));
        assert_boxes_cover(&map, info.first_wall, &ROWS, 0.5);
        // Runs merged down the rows: the top and bottom rows, the two side columns' middle
        // runs (merged over two rows), the unknown cell.
        assert_eq!(info.walls, 5, "{:?}", &map.obstacles);
        maps.push(map);
    }
    assert_eq!(maps[0].obstacles, maps[1].obstacles);
    assert_eq!(maps[0].obstacles, maps[2].obstacles);
}

/// The walls of a loaded grid map as rows of `#` (wall) and `.` (free), row 0 at the top: each
/// cell is a wall when its centre is inside one of the map's wall boxes.
/// Whether `o` is a box whose inside holds the point (x, y).
fn box_covers(o: &Obstacle, x: f32, y: f32) -> bool {
    match o {
        Obstacle::Box {
            center,
            half_extents,
            ..
        } => (x - center[0]).abs() < half_extents[0] && (y - center[1]).abs() < half_extents[1],
        _ => false,
    }
}

fn wall_rows(map: &Map, info: &rlnn_core::world::GridInfo) -> Vec<String> {
    let (w, h, r) = (info.width as usize, info.height as usize, info.resolution);
    (0..h)
        .map(|row| {
            (0..w)
                .map(|col| {
                    let (x, y) = ((col as f32 + 0.5) * r, ((h - 1 - row) as f32 + 0.5) * r);
                    let wall = map.obstacles[info.first_wall..]
                        .iter()
                        .any(|o| box_covers(o, x, y));
                    if wall { '#' } else { '.' }
                })
                .collect()
        })
        .collect()
}

/// `n` rows of `row`.
fn rows_of(n: usize, row: &str) -> Vec<String> {
    vec![row.to_string(); n]
}

#[test]
fn pgms_of_8_and_16_bits_binary_and_ascii_make_the_grids_the_image_crate_made_of_them() {
    // Each fixture loaded as a map_server map of 0.5 m cells (free below occupancy 0.196, so grey
    // 206 and up is free); the rows, free cells and wall boxes are what the decoder before
    // world/grid_image.rs (image 0.25.10) gave for the same files.
    let all_grey = [
        rows_of(12, "################"),
        rows_of(1, "##############.."),
        rows_of(3, "................"),
    ]
    .concat();
    let wide = [
        rows_of(25, "################################"),
        rows_of(1, "#######################.#......."),
        rows_of(6, "................................"),
    ]
    .concat();
    let wide_maxval_1000 = [
        rows_of(25, "################################"),
        rows_of(1, "######.........................."),
        rows_of(6, "................................"),
    ]
    .concat();
    let cases = [
        ("p5_8bit.pgm", &all_grey, 50, 2),
        ("p2_8bit.pgm", &all_grey, 50, 2),
        ("p5_16bit.pgm", &wide, 200, 3),
        ("p2_16bit.pgm", &wide, 200, 3),
        ("p5_16bit_maxval1000.pgm", &wide_maxval_1000, 218, 2),
    ];
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/grid_images");
    let dir = Scratch::new("pgm-kinds");
    for (name, rows, free, walls) in cases {
        dir.write(name, &std::fs::read(fixtures.join(name)).unwrap());
        let yaml = dir.write("grid.yaml", YAML.replace("grid.pgm", name).as_bytes());
        let (map, info) = Map::load_with_grid(&yaml).unwrap_or_else(|e| panic!("{name}: {e}"));
        let info = info.expect("a grid map");
        assert_eq!(&wall_rows(&map, &info), rows, "{name}");
        assert_eq!((info.free_cells, info.walls), (free, walls), "{name}");
    }
}

#[test]
fn negate_and_the_thresholds_decide_which_cells_are_free() {
    let dir = Scratch::new("thresholds");
    // negate: dark cells are free; the 205 grey (occupancy 0.80 negated) is occupied.
    let negated: Vec<u8> = p5()
        .iter()
        .enumerate()
        .map(|(i, &v)| if i < 11 { v } else { 255 - v })
        .collect();
    let yaml = YAML.replace("negate: 0", "negate: 1");
    let path = grid_map(&dir, "grid.pgm", &negated, &yaml, (1.0, 1.0));
    let (_, info) = Map::load_with_grid(&path).unwrap();
    assert_eq!(info.unwrap().free_cells, 7);
    // A free threshold above the unknown grey's occupancy (0.196) frees that cell too.
    let yaml = YAML.replace("free_thresh: 0.196", "free_thresh: 0.2");
    let path = grid_map(&dir, "grid.pgm", &p5(), &yaml, (1.0, 1.0));
    let (map, info) = Map::load_with_grid(&path).unwrap();
    let info = info.unwrap();
    assert_eq!(info.free_cells, 8);
    let freed = ["######", "#....#", "#....#", "######"];
    assert_boxes_cover(&map, info.first_wall, &freed, 0.5);
}

#[test]
fn the_robot_in_a_grid_map_senses_and_hits_its_walls() {
    let dir = Scratch::new("env");
    // A 40 x 20 cell room of 0.1 m, walls one cell thick.
    let (w, h) = (40, 20);
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    for r in 0..h {
        for c in 0..w {
            let wall = r == 0 || r == h - 1 || c == 0 || c == w - 1;
            bytes.push(if wall { 0 } else { 254 });
        }
    }
    let yaml = YAML.replace("resolution: 0.5", "resolution: 0.1");
    let path = grid_map(&dir, "room.pgm", &bytes, &yaml, (3.3, 1.0));
    let map = Map::load(&path).unwrap();
    // The same room written shape by shape: walls 0.1 m thick inside a 4 x 2 m arena.
    let written = Map::from_toml_str(
        "name = \"room\"\n[arena]\nwidth = 4.0\nheight = 2.0\n[start]\nx = 3.3\ny = 1.0\ntheta = 0.0\n\
         [[obstacles]]\nshape = \"box\"\ncenter = [2.0, 1.95]\nhalf_extents = [2.0, 0.05]\n\
         [[obstacles]]\nshape = \"box\"\ncenter = [2.0, 0.05]\nhalf_extents = [2.0, 0.05]\n\
         [[obstacles]]\nshape = \"box\"\ncenter = [0.05, 1.0]\nhalf_extents = [0.05, 0.9]\n\
         [[obstacles]]\nshape = \"box\"\ncenter = [3.95, 1.0]\nhalf_extents = [0.05, 0.9]\n",
        "written room",
    )
    .unwrap();
    let mut from_grid = Env::new(&map, &EnvConfig::default()).unwrap();
    let mut by_hand = Env::new(&written, &EnvConfig::default()).unwrap();
    // Facing the east wall 0.6 m away: the front sensors read it, then the robot hits it.
    let mut collided = false;
    for step in 0..40 {
        for (a, b) in from_grid.observation().iter().zip(by_hand.observation()) {
            assert!((a - b).abs() < 1e-4, "step {step}: {a} against {b}");
        }
        let (_, out) = from_grid.step(Action::ALL[0]).unwrap();
        let (_, hand) = by_hand.step(Action::ALL[0]).unwrap();
        assert_eq!(out.collided, hand.collided, "step {step}");
        collided |= out.collided;
    }
    assert!(collided, "driving ahead never met the grid's wall");
}

fn refused(path: &Path, needles: &[&str]) {
    let err = Map::load(path).expect_err("the map is refused");
    // Python raises MapError for these, as for any invalid map.
    assert!(
        matches!(
            err,
            Error::Parse { .. } | Error::InvalidMap { .. } | Error::Io { .. }
        ),
        "{err:?}"
    );
    let text = err.to_string();
    assert_eq!(text.lines().count(), 1, "one line: {text}");
    for n in needles {
        assert!(text.contains(n), "`{n}` missing from: {text}");
    }
}

#[test]
fn bad_grid_input_is_refused_in_one_line_naming_its_file() {
    let dir = Scratch::new("bad");
    let start = (1.0, 1.0);
    let case = |yaml: &str, image: &[u8]| grid_map(&dir, "grid.pgm", image, yaml, start);
    refused(&case(YAML, b"P5\n6 4\n255\nab"), &["grid.pgm", "decode"]);
    refused(&case(YAML, b"this is no image"), &["grid.pgm"]);
    refused(
        &case(YAML, b"P5\n100000 100000\n255\n"),
        &["grid.pgm", "16384"],
    );
    refused(
        &case(&YAML.replace("0.5", "0.0"), &p5()),
        &["grid.yaml", "resolution"],
    );
    refused(
        &case(&YAML.replace("0.5", "-1"), &p5()),
        &["grid.yaml", "resolution"],
    );
    refused(
        &case(&YAML.replace("0.5", ".nan"), &p5()),
        &["grid.yaml", "resolution"],
    );
    refused(
        &case(&YAML.replace("0.65", "1.5"), &p5()),
        &["grid.yaml", "occupied_thresh"],
    );
    refused(
        &case(&YAML.replace("0.196", "0.9"), &p5()),
        &["grid.yaml", "free_thresh"],
    );
    refused(&case("image: [unclosed\n", &p5()), &["grid.yaml", "YAML"]);
    refused(
        &case(&(YAML.to_string() + "mode: raw\n"), &p5()),
        &["grid.yaml", "raw"],
    );
    let missing = case(&YAML.replace("grid.pgm", "nowhere.pgm"), &p5());
    refused(&missing, &["nowhere.pgm"]);
    // 100 km of cells at 1 m: past the largest arena.
    let wide = format!("P5\n{} 2\n255\n", 16_000).into_bytes();
    refused(
        &case(
            &YAML.replace("0.5", "1.0"),
            &[wide, vec![254; 32_000]].concat(),
        ),
        &["1000 m"],
    );
    // The start in a wall cell, or touching the walls.
    refused(
        &grid_map(&dir, "grid.pgm", &p5(), YAML, (0.25, 0.25)),
        &["start", "wall cell"],
    );
    refused(
        &grid_map(&dir, "grid.pgm", &p5(), YAML, (0.75, 0.6)),
        &["start", "touches"],
    );
    // Both an arena and a grid.
    let both = dir.write(
        "both.toml",
        b"name = \"x\"\n[arena]\nwidth = 3.0\nheight = 2.0\n[grid]\nyaml = \"grid.yaml\"\n[start]\nx = 1.0\ny = 1.0\ntheta = 0.0\n",
    );
    refused(&both, &["not both"]);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Images that are truncated, mangled or not images at all, behind a PGM, PNG or no header:
    /// refused in one line (or read, if they happen to decode), never a panic.
    #[test]
    fn mangled_images_never_panic(
        header in proptest::prop_oneof![
            proptest::strategy::Just(b"P5\n6 4\n255\n".to_vec()),
            proptest::strategy::Just(b"P2\n3 3\n255\n".to_vec()),
            proptest::strategy::Just(b"\x89PNG\r\n\x1a\n".to_vec()),
            proptest::strategy::Just(Vec::new()),
        ],
        body in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..120),
        resolution in proptest::prop_oneof![
            proptest::strategy::Just("0.5".to_string()),
            proptest::strategy::Just("1e30".to_string()),
            proptest::strategy::Just("-0.0".to_string()),
        ],
    ) {
        let dir = Scratch::new("fuzz");
        let yaml = YAML.replace("0.5", &resolution);
        let path = grid_map(&dir, "grid.pgm", &[header, body].concat(), &yaml, (1.0, 1.0));
        if let Err(e) = Map::load(&path) {
            proptest::prop_assert_eq!(e.to_string().lines().count(), 1, "{}", e);
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Random speckled grids: every wall cell in exactly one merged box, no free cell in any.
    #[test]
    fn merged_boxes_cover_exactly_the_wall_cells_of_random_grids(
        cells in proptest::collection::vec(proptest::prelude::any::<bool>(), 20 * 16),
    ) {
        let (w, h) = (20, 16);
        // The bottom-left 0.8 m square is free, for the robot to start in.
        let rows: Vec<String> = (0..h)
            .map(|r| {
                (0..w)
                    .map(|c| {
                        let start_room = c < 8 && r >= h - 8;
                        if !start_room && cells[r * w + c] { '#' } else { '.' }
                    })
                    .collect()
            })
            .collect();
        let mut image = format!("P5\n{w} {h}\n255\n").into_bytes();
        image.extend(rows.iter().flat_map(|r| r.bytes().map(grey)));
        let dir = Scratch::new("speckle");
        let yaml = YAML.replace("0.5", "0.1");
        let path = grid_map(&dir, "grid.pgm", &image, &yaml, (0.4, 0.4));
        let (map, info) = Map::load_with_grid(&path).unwrap();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        assert_boxes_cover(&map, info.unwrap().first_wall, &rows, 0.1);
    }
}

/// A P5 image of `w x h` cells, `wall(row, col)` (row 0 at the top) black, the rest free.
fn image_of(w: usize, h: usize, wall: impl Fn(usize, usize) -> bool) -> Vec<u8> {
    let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
    for r in 0..h {
        bytes.extend((0..w).map(|c| if wall(r, c) { 0 } else { 254 }));
    }
    bytes
}

/// 40 x 20 cells of 0.1 m: an 18 x 18 cell room on the right (cols 21..=38, rows 1..=18) and a
/// corridor two cells high (rows 9 and 10) from the left edge into it, through the image's
/// centre. The room's four middle cells are the most open (9 cells from the walls).
fn room_and_corridor(r: usize, c: usize) -> bool {
    let room = (21..=38).contains(&c) && (1..=18).contains(&r);
    let corridor = c <= 20 && (9..=10).contains(&r);
    !(room || corridor)
}

/// `dir/room.yaml` (0.1 m cells) beside `room.pgm`.
fn room_yaml(dir: &Scratch, image: &[u8]) -> PathBuf {
    dir.write("room.pgm", image);
    let yaml = YAML
        .replace("grid.pgm", "room.pgm")
        .replace("resolution: 0.5", "resolution: 0.1");
    dir.write("room.yaml", yaml.as_bytes())
}

#[test]
fn a_map_server_yaml_loads_as_a_map_named_for_it_starting_at_its_most_open_cell() {
    let dir = Scratch::new("yaml");
    let yaml = room_yaml(&dir, &image_of(40, 20, room_and_corridor));
    let (map, info) = Map::resolve_with_grid(yaml.to_str().unwrap()).unwrap();
    let info = info.expect("a grid map");
    assert_eq!(map.name, "room");
    assert_eq!((map.arena.width, map.arena.height), (4.0, 2.0));
    assert_eq!(
        (info.width, info.height, info.walls),
        (40, 20, map.obstacles.len())
    );
    // The room's middle cells tie at 9 cells of clearance (the image's centre is in the narrow
    // corridor); the two nearest the image's centre tie again, and the top one of them wins:
    // row 9, column 29, whose centre is at (2.95, 1.05).
    assert!((map.start.x - 2.95).abs() < 1e-6, "{:?}", map.start);
    assert!((map.start.y - 1.05).abs() < 1e-6, "{:?}", map.start);
    assert_eq!(map.start.theta, 0.0);
    // The same through Map::load, and the robot drives in it.
    assert_eq!(Map::load(&yaml).unwrap(), map);
    let mut env = Env::new(&map, &EnvConfig::default()).unwrap();
    env.step(Action::ALL[0]).unwrap();
}

#[test]
fn a_start_given_to_a_yaml_map_is_used_and_checked_like_any_start() {
    let dir = Scratch::new("yaml-start");
    let yaml = room_yaml(&dir, &image_of(40, 20, room_and_corridor));
    let path = yaml.to_str().unwrap();
    let at = |x, y| Map::resolve_starting_at(path, Some(Pose2::new(x, y, 1.5)));
    let (map, _) = at(2.5, 1.0).unwrap();
    assert_eq!(map.start, Pose2::new(2.5, 1.0, 1.5));
    let text = at(0.5, 0.5).unwrap_err().to_string();
    assert!(
        text.contains("room.yaml: start:") && text.contains("wall cell"),
        "{text}"
    );
    let text = at(5.0, 1.0).unwrap_err().to_string();
    assert!(text.contains("outside the grid"), "{text}");
    // In the corridor: a free cell, but the robot touches its walls.
    let text = at(1.0, 1.0).unwrap_err().to_string();
    assert!(text.contains("touches the grid's walls"), "{text}");
}

#[test]
fn a_yaml_map_where_the_robot_fits_nowhere_is_refused_saying_so() {
    let dir = Scratch::new("yaml-narrow");
    // Only the corridor, 0.2 m high, is free: too narrow for the 0.5 m robot.
    let yaml = room_yaml(&dir, &image_of(40, 20, |r, _| !(9..=10).contains(&r)));
    refused(
        &yaml,
        &[
            "room.yaml",
            "start",
            "fits nowhere",
            "from the nearest wall cell",
        ],
    );
    let yaml = room_yaml(&dir, &image_of(40, 20, |_, _| true));
    refused(&yaml, &["room.yaml", "start", "no free cell"]);
}

#[test]
fn a_start_outside_the_grid_is_refused_as_outside_not_as_a_wall_cell() {
    let dir = Scratch::new("outside");
    for start in [(9.0, 1.0), (-1.0, 1.0), (1.0, 2.5)] {
        let path = grid_map(&dir, "grid.pgm", &p5(), YAML, start);
        let err = Map::load(&path).unwrap_err().to_string();
        assert!(
            err.contains("start") && err.contains("outside the grid") && !err.contains("wall cell"),
            "{start:?}: {err}"
        );
    }
    let path = grid_map(&dir, "grid.pgm", &p5(), YAML, (1.0, 1.0));
    let err =
        Map::resolve_starting_at(path.to_str().unwrap(), Some(Pose2::new(f32::NAN, 1.0, 0.0)))
            .unwrap_err()
            .to_string();
    assert!(err.contains("start") && err.contains("finite"), "{err}");
}

#[test]
fn a_one_cell_image_is_refused_as_too_small_for_the_robot() {
    let dir = Scratch::new("one-cell");
    for cell in [0u8, 254] {
        let path = grid_map(
            &dir,
            "grid.pgm",
            &[b"P5\n1 1\n255\n".as_slice(), &[cell]].concat(),
            YAML,
            (0.25, 0.25),
        );
        let err = Map::load(&path).unwrap_err().to_string();
        assert!(
            err.contains("grid.pgm")
                && err.contains("1 x 1 cells")
                && err.contains("too small for the robot"),
            "{err}"
        );
    }
}

#[test]
fn an_empty_grid_yaml_or_image_is_refused_naming_its_key() {
    let dir = Scratch::new("empty-key");
    let map = dir.write(
        "map.toml",
        b"name = \"x\"\n[grid]\nyaml = \"\"\n[start]\nx = 1.0\ny = 1.0\n",
    );
    refused(&map, &["map.toml", "grid.yaml", "empty"]);
    let path = grid_map(
        &dir,
        "grid.pgm",
        &p5(),
        &YAML.replace("image: grid.pgm", "image: \"\""),
        (1.0, 1.0),
    );
    refused(&path, &["grid.yaml", "`image`", "empty"]);
}

#[test]
fn a_start_given_to_a_map_with_several_starts_is_refused() {
    let err = Map::resolve_starting_at("swarm", Some(Pose2::new(1.0, 1.0, 0.0)))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("starts") && err.contains("[[starts]]"),
        "{err}"
    );
    // A map with one start takes it in place of its own.
    let (map, _) = Map::resolve_starting_at("paper", Some(Pose2::new(1.2, 1.3, 0.5))).unwrap();
    assert_eq!(map.start, Pose2::new(1.2, 1.3, 0.5));
}
