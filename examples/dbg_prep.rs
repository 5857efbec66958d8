use dembreak::oedometer::{SceneConfig, sample};
fn main() {
    let mut c = SceneConfig::default();
    c.numerics.density_scale = 100.0;
    let h = c.initial_height();
    println!("h_target {h}");
    let r = sample::prepare(&c);
    println!("{:?}", r.map(|x| x.1));
}
