//! The Linker hand descriptions (written by `scripts/embodiments/linker_hand.py`) against the
//! figures of their upstream sources (tags as in `embodiments/linker_hand/README.md`): the L20_8
//! joint tables of SignBot's hands (LS `linker_hand_l20_8_{right,left}.urdf`), the 15-DoF order,
//! the zero-pose and test-pose fingertip positions (Pinocchio forward kinematics), the link
//! inertials (LS = SB) and the full L20 with its mimic joints (LS `isaac_gym_urdf/l20`). The
//! figures are copied here.

// The figures are copied digit for digit from the published tables (1.57 is a published limit, not
// an approximation of π/2).
#![allow(clippy::approx_constant, clippy::excessive_precision)]

use nalgebra::{Matrix3, Vector3};
use signbot_core::kinematics;
use signbot_core::model::{BaseJoint, JointKind, RobotModel};
use signbot_core::spatial::Se3;

const RIGHT: &str = include_str!("../linker_hand_right.urdf");
const LEFT: &str = include_str!("../linker_hand_left.urdf");
const L20: &str = include_str!("../linker_hand_l20_right.urdf");

fn load(urdf: &str) -> RobotModel {
    RobotModel::from_urdf_str(urdf, BaseJoint::Fixed).expect("a valid hand model")
}

/// One joint: `limits` = (lower, upper, effort, velocity) for the active joints, `None` for the
/// joints SignBot fixes and for the tip frames.
struct Row {
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: Option<(f64, f64, f64, f64)>,
}

const fn rev(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: (f64, f64, f64, f64),
) -> Row {
    Row {
        name,
        parent,
        child,
        xyz,
        rpy,
        axis,
        limits: Some(limits),
    }
}

const fn fixed(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
) -> Row {
    Row {
        name,
        parent,
        child,
        xyz,
        rpy,
        axis: [0.0; 3],
        limits: None,
    }
}

/// link, mass, CoM, [ixx, iyy, izz, ixy, ixz, iyz].
type InertialRow = (&'static str, f64, [f64; 3], [f64; 6]);

/// L20 joint: name, axis, lower, upper, mimic (source, multiplier; offset 0).
type L20Row = (
    &'static str,
    [f64; 3],
    f64,
    f64,
    Option<(&'static str, f64)>,
);

/// LS `linker_hand_l20_8_right.urdf`: SignBot's right L20_8 (joint types as SignBot, link names
/// `*_Link*`).
#[rustfmt::skip]
const L20_8_RIGHT: &[Row] = &[
    fixed("thumb_joint0", "base_link", "thumb_Link0", [-0.0025189, 0.0050821, 0.052292], [0.0, 0.0, 0.0]),
    rev("thumb_joint1", "thumb_Link0", "thumb_Link1", [0.024705, 0.00083336, -0.00445], [0.0, -0.15521, 0.0], [0.0, 0.0, 1.0], (-1.57, 0.0, 100.0, 1.0)),
    fixed("thumb_joint2", "thumb_Link1", "thumb_Link2", [0.011959, 0.030795, 0.0066455], [0.0, 0.15521, 0.0]),
    rev("thumb_joint3", "thumb_Link2", "thumb_Link3", [-0.0011, 0.044701, 0.034112], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("thumb_joint4", "thumb_Link3", "thumb_Link4", [-0.01277, 0.030981, 0.015322], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("thumb_joint", "thumb_Link4", "thumb_Link5", [0.0040253, 0.030887, 0.0073227], [0.0, 0.0, 0.0]),
    fixed("index_joint0", "base_link", "index_Link0", [-0.028565, 0.026698, 0.15421], [0.0, 0.0, 0.0]),
    rev("index_joint1", "index_Link0", "index_Link1", [0.013815, 0.0047959, 0.0], [0.0, 0.016705, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("index_joint2", "index_Link1", "index_Link2", [-0.0041946, -0.0024865, 0.044819], [0.0, -0.016705, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("index_joint3", "index_Link2", "index_Link3", [0.0084126, 0.0056405, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("index_joint4", "index_Link3", "index_Link4", [-0.013709, -0.0073962, 0.024981], [0.0, 0.0, 0.0]),
    fixed("middle_joint0", "base_link", "middle_Link0", [-0.033299, 0.0050984, 0.1587], [0.0, 0.0, 0.0]),
    rev("middle_joint1", "middle_Link0", "middle_Link1", [0.013815, 0.0047959, 0.0], [0.0, 0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("middle_joint2", "middle_Link1", "middle_Link2", [-0.0088902, -0.0024865, 0.044129], [0.0, -0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("middle_joint3", "middle_Link2", "middle_Link3", [0.0084126, 0.0056405, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("middle_joint4", "middle_Link3", "middle_Link4", [-0.013709, -0.0073962, 0.024981], [0.0, -0.15519, 0.0]),
    fixed("ring_joint0", "base_link", "ring_Link0", [-0.030994, -0.016502, 0.15421], [0.0, 0.0, 0.0]),
    rev("ring_joint1", "ring_Link0", "ring_Link1", [0.013815, 0.0047959, 0.0], [0.0, 0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("ring_joint2", "ring_Link1", "ring_Link2", [-0.0088902, -0.0024865, 0.044129], [0.0, -0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("ring_joint3", "ring_Link2", "ring_Link3", [0.0084126, 0.0056405, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("ring_joint4", "ring_Link3", "ring_Link4", [-0.013709, -0.0073962, 0.024981], [0.0, 0.0, 0.0]),
    fixed("little_joint0", "base_link", "little_Link0", [-0.02737, -0.038102, 0.14521], [0.0, 0.0, 0.0]),
    rev("little_joint1", "little_Link0", "little_Link1", [0.013815, 0.0047959, 0.0], [0.0, 0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("little_joint2", "little_Link1", "little_Link2", [-0.0088902, -0.0024865, 0.044129], [0.0, -0.12219, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("little_joint3", "little_Link2", "little_Link3", [0.0084126, 0.0056405, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("little_joint4", "little_Link3", "little_Link4", [-0.013709, -0.0073962, 0.024981], [0.0, -0.15519, 0.0]),
];
/// LS `linker_hand_l20_8_left.urdf`: SignBot's left L20_8 (LinkerBot's left model; tip joint
/// `thumb_joint5`).
#[rustfmt::skip]
const L20_8_LEFT: &[Row] = &[
    fixed("thumb_joint0", "base_link", "thumb_Link0", [-0.0025188, -0.0050821, 0.052292], [0.0, 0.0, 0.0]),
    rev("thumb_joint1", "thumb_Link0", "thumb_Link1", [0.024508, -0.00083332, -0.00845], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("thumb_joint2", "thumb_Link1", "thumb_Link2", [0.010985, -0.030795, 0.012414], [0.0, 0.0, 0.0]),
    rev("thumb_joint3", "thumb_Link2", "thumb_Link3", [-0.0010999, -0.044701, 0.034112], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], (-1.57, 0.0, 100.0, 1.0)),
    rev("thumb_joint4", "thumb_Link3", "thumb_Link4", [-0.01277, -0.030981, 0.015322], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], (-1.57, 0.0, 100.0, 1.0)),
    fixed("thumb_joint5", "thumb_Link4", "thumb_Link5", [0.0040254, -0.030887, 0.0073227], [0.0, 0.0, 0.0]),
    fixed("index_joint0", "base_link", "index_Link0", [-0.025865, -0.026698, 0.15421], [0.0, 0.0, 0.0]),
    rev("index_joint1", "index_Link0", "index_Link1", [0.011115, -0.0047959, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("index_joint2", "index_Link1", "index_Link2", [-0.0034454, 0.0010465, 0.044883], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("index_joint3", "index_Link2", "index_Link3", [0.0084126, -0.0012, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("index_joint4", "index_Link3", "index_Link4", [-0.013709, 0.0063957, 0.024981], [0.0, 0.0, 0.0]),
    fixed("middle_joint0", "base_link", "middle_Link0", [-0.030599, -0.0050984, 0.1587], [0.0, 0.0, 0.0]),
    rev("middle_joint1", "middle_Link0", "middle_Link1", [0.011115, -0.0047959, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("middle_joint2", "middle_Link1", "middle_Link2", [-0.0034454, 0.0010465, 0.044883], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("middle_joint3", "middle_Link2", "middle_Link3", [0.0084126, -0.0012, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("middle_joint4", "middle_Link3", "middle_Link4", [-0.013709, 0.0063957, 0.024981], [0.0, 0.0, 0.0]),
    fixed("ring_joint0", "base_link", "ring_Link0", [-0.028294, 0.016502, 0.15421], [0.0, 0.0, 0.0]),
    rev("ring_joint1", "ring_Link0", "ring_Link1", [0.011115, -0.0047959, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("ring_joint2", "ring_Link1", "ring_Link2", [-0.0034454, 0.0010465, 0.044883], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("ring_joint3", "ring_Link2", "ring_Link3", [0.0084126, -0.0012, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("ring_joint4", "ring_Link3", "ring_Link4", [-0.013709, 0.0063957, 0.024981], [0.0, 0.0, 0.0]),
    fixed("little_joint0", "base_link", "little_Link0", [-0.02467, 0.038102, 0.14521], [0.0, 0.0, 0.0]),
    rev("little_joint1", "little_Link0", "little_Link1", [0.011115, -0.0047959, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("little_joint2", "little_Link1", "little_Link2", [-0.0034454, 0.0010465, 0.044883], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    rev("little_joint3", "little_Link2", "little_Link3", [0.0084126, -0.0012, 0.03069], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], (0.0, 1.57, 100.0, 1.0)),
    fixed("little_joint4", "little_Link3", "little_Link4", [-0.013709, 0.0063957, 0.024981], [0.0, 0.0, 0.0]),
];
/// Link inertials, right (LS = SB).
#[rustfmt::skip]
const INERTIALS_RIGHT: &[InertialRow] = &[
    ("base_link", 0.123326285498226, [-0.0113061025809223, -0.0038055663763316, 0.0873913681156815], [0.000200721355311298, 0.000118741818559205, 0.000108127471443593, 4.12865830580894E-07, 9.96838692736699E-06, -1.60977236510246E-06]),
    ("thumb_Link0", 0.0027479816488629, [0.0127888844148765, 0.0025056143806629, 0.00163117049187075], [2.95789888830466E-07, 9.81467672681152E-08, 2.81862925103257E-07, -1.62806813153186E-08, -1.23982992650205E-08, -1.15851428140925E-08]),
    ("thumb_Link1", 0.00188085018053717, [-0.000388191376555297, 0.0129264850793169, 0.00568707091896595], [3.37190409676322E-07, 1.02097197789309E-07, 2.70389112606704E-07, -2.44853192939051E-08, -1.66986066227112E-08, -6.87898701823922E-08]),
    ("thumb_Link2", 0.0205093549478, [-0.0106232125707746, 0.0208041852381836, 0.016156859517091], [8.50818493763555E-06, 3.61816733622113E-06, 5.8216198025765E-06, -5.11757638443829E-08, -9.70723799181474E-09, -2.69934670026822E-06]),
    ("thumb_Link3", 0.00483279087902646, [-0.00937364418205199, 0.011816387588453, 0.00400538324195471], [6.14074703600756E-07, 3.38251586535654E-07, 3.26767185043555E-07, -4.40970850551354E-09, -3.573213449819E-09, -1.33217716193531E-07]),
    ("thumb_Link4", 0.006570628325996, [0.00305557998950846, 0.010540033594138, 0.00593691700779922], [5.94014956818555E-07, 1.85302094207181E-07, 5.06856792722214E-07, -8.72726738676585E-10, -6.51049447742114E-10, -8.54756626588977E-08]),
    ("thumb_Link5", 1.5707963267949E-06, [-0.000999999999999997, 5.55111512312578E-17, 2.77555756156289E-17], [1.96349540849362E-13, 6.21773546022981E-13, 6.21773546022981E-13, 1.86043755941221E-27, 1.2056040025351E-27, -2.40741243048404E-35]),
    ("index_Link0", 0.000858839135852862, [0.00852427244361481, -5.4820016368029E-07, 0.00224749563515203], [3.48992863972832E-08, 2.50587365413743E-08, 4.06384392030603E-08, 1.65137069150687E-13, -4.85001209497507E-09, 5.41402807974457E-14]),
    ("index_Link1", 0.00458484125740416, [-0.00107024288897951, -0.00480727468681667, 0.0231536655828075], [7.09893176518845E-07, 7.202693207552E-07, 1.39125665986301E-07, -8.94994956704343E-12, 1.88968847883072E-08, -1.57606303035954E-10]),
    ("index_Link2", 0.00240934323183077, [0.00281611035821514, -0.00237409676687409, 0.0165997894729373], [2.38074189088981E-07, 1.83473133572104E-07, 9.81838015555736E-08, 9.33413961514399E-12, -1.15487150581459E-08, -9.68045561523977E-12]),
    ("index_Link3", 0.00356154720467888, [-0.00677471322950168, -0.00820933237484531, 0.00971464774484476], [2.41602221543606E-07, 2.43508466040559E-07, 1.2162217329482E-07, 3.51302583623892E-12, 3.31630131872848E-08, -4.5385928548178E-12]),
    ("index_Link4", 1.5707963267949E-06, [3.46944695195361E-18, -0.00100000000000001, 1.53210777398272E-14], [6.2177354602298E-13, 1.96349540849362E-13, 6.2177354602298E-13, -2.25330238998127E-28, 0.0, 6.5286020710778E-24]),
    ("middle_Link0", 0.000858839135852863, [0.00852427244361481, -5.47869302452986E-07, 0.00224749563523274], [3.48992863972833E-08, 2.50587365413906E-08, 4.06384392030441E-08, 1.64423083008909E-13, -4.85001209499935E-09, 5.6433820501165E-14]),
    ("middle_Link1", 0.00458483882014784, [-0.00350203271805096, -0.00480727416294215, 0.0229122921831534], [6.99608781774512E-07, 7.20268846999361E-07, 1.49409551348398E-07, 7.65222110592338E-12, 7.82372440962121E-08, -1.57608571413076E-10]),
    ("middle_Link2", 0.00240934323182869, [0.00281611035822291, -0.00237409676645905, 0.0165997894730083], [2.38074190422488E-07, 1.83473134975652E-07, 9.81838016255365E-08, 9.33413932975624E-12, -1.15487156821823E-08, -9.68045800582998E-12]),
    ("middle_Link3", 0.00356154702314167, [-0.00677471325802806, -0.00820933242664802, 0.00971464690384688], [2.41602168601806E-07, 2.43508442311359E-07, 1.21622186227158E-07, 3.51220400018944E-12, 3.31630318851912E-08, -4.56318261870862E-12]),
    ("middle_Link4", 1.5707963267949E-06, [0.0, -0.000999999999999999, 0.0], [6.2177354602298E-13, 1.96349540849362E-13, 6.2177354602298E-13, 3.6090645323545E-28, -6.31088724176809E-30, 2.48023790234212E-27]),
    ("ring_Link0", 0.000858839135852859, [0.0085242724436148, -5.48200163687229E-07, 0.002247495635152], [3.48992863972832E-08, 2.50587365413742E-08, 4.06384392030601E-08, 1.65137069250275E-13, -4.85001209497508E-09, 5.4140280954195E-14]),
    ("ring_Link1", 0.00458483882014758, [-0.00350203271805002, -0.00480727416294221, 0.0229122921831527], [6.9960878169245E-07, 7.20268843852331E-07, 1.49409548283428E-07, 7.65222169980857E-12, 7.82372446624486E-08, -1.57608571375533E-10]),
    ("ring_Link2", 0.00240934323183324, [0.00281611035815281, -0.00237409676653193, 0.0165997894729898], [2.3807419050145E-07, 1.83473134972675E-07, 9.81838015437648E-08, 9.33413778908854E-12, -1.15487153314715E-08, -9.68045755081946E-12]),
    ("ring_Link3", 0.00356154903205527, [-0.00677471636535022, -0.00820933458651695, 0.00971465551785172], [2.41602367867512E-07, 2.43508642874659E-07, 1.21622199757416E-07, 3.49143851893484E-12, 3.3163052565526E-08, -4.49480948823195E-12]),
    ("ring_Link4", 1.5707963267949E-06, [0.0, -0.000999999999999997, 1.53765888910584E-14], [6.2177354602298E-13, 1.96349540849362E-13, 6.2177354602298E-13, -1.9914472310433E-28, -1.20370621524202E-34, 6.52842991017484E-24]),
    ("little_Link0", 0.000858839135852863, [0.00852427244361481, -5.47869302421761E-07, 0.00224749563523269], [3.48992863972833E-08, 2.50587365413906E-08, 4.0638439203044E-08, 1.64423082970094E-13, -4.85001209499933E-09, 5.64338204517327E-14]),
    ("little_Link1", 0.0045848388201481, [-0.00350203271805184, -0.00480727416294215, 0.0229122921831543], [6.99608781891238E-07, 7.20268846173722E-07, 1.49409550406033E-07, 7.65222155116069E-12, 7.82372438226304E-08, -1.57608571385123E-10]),
    ("little_Link2", 0.00240934323183291, [0.00281611035821901, -0.00237409676645414, 0.0165997894729828], [2.38074189324229E-07, 1.83473133774045E-07, 9.8183801522304E-08, 9.33413936794808E-12, -1.15487151489112E-08, -9.68045781839015E-12]),
    ("little_Link3", 0.00356155185691266, [-0.00677471782061762, -0.00820933218971997, 0.00971466112687147], [2.41602632864327E-07, 2.43508952275062E-07, 1.21622281735752E-07, 3.45735490646533E-12, 3.31631270866061E-08, -4.57284167436758E-12]),
    ("little_Link4", 1.57079632679489E-06, [0.0, -0.001, 0.0], [6.21773546022976E-13, 1.96349540849362E-13, 6.21773546022976E-13, 1.19902072861388E-28, -6.31088724176809E-30, 2.05474143236594E-27]),
];
/// Link inertials, left (LS = SB).
#[rustfmt::skip]
const INERTIALS_LEFT: &[InertialRow] = &[
    ("base_link", 0.116519983042262, [-0.0102819628820777, 0.00352641851193297, 0.0845625151460371], [0.00019944210307509, 0.000117228286374775, 0.000108619139525183, -7.05605431038632E-07, 9.49122643259644E-06, 1.03483331654002E-06]),
    ("thumb_Link0", 0.00274800455467183, [0.012788845174661, -0.00250559878805773, 0.00163109877141342], [2.95792392813721E-07, 9.81491501739537E-08, 2.81863306848207E-07, 1.62810384545754E-08, -1.23984593797188E-08, 1.15849987920073E-08]),
    ("thumb_Link1", 0.00188075940671965, [-0.00106504889667033, -0.012927050674077, 0.00955894076219203], [3.40676510335949E-07, 1.02091139582549E-07, 2.66867138572437E-07, 1.35509929341513E-08, -5.69505648876837E-09, 7.17417344337338E-08]),
    ("thumb_Link2", 0.0205071145290538, [-0.0106242248600186, -0.0208033821034288, 0.016157542171647], [8.50741595986471E-06, 3.61783039629938E-06, 5.82101723613586E-06, 5.13839853450391E-08, -9.48916013077135E-09, 2.69972846254833E-06]),
    ("thumb_Link3", 0.00483280693949485, [-0.0093736734679329, -0.0118164751838698, 0.00400538635570426], [6.14077937948021E-07, 3.38252728462671E-07, 3.26769226661329E-07, 4.41097239264613E-09, -3.5736559143174E-09, 1.33218100240235E-07]),
    ("thumb_Link4", 0.00657025745665106, [0.0030560377626466, -0.0105400390647686, 0.00593674130309291], [5.93984229624015E-07, 1.85296598190338E-07, 5.0682843415754E-07, 8.88862926035374E-10, -6.67254732405914E-10, 8.54877543904726E-08]),
    ("thumb_Link5", 1.5707963267949E-06, [-0.000999999999998228, -1.88237025966487E-09, -7.70605801392321E-13], [1.96349540850869E-13, 6.21773546021472E-13, 6.21773546022979E-13, -8.00805494173519E-19, -3.2783414214898E-22, -6.17105257037281E-28]),
    ("index_Link0", 0.000858838601128305, [0.00582427470614546, 5.50368080415309E-07, 0.00224749650949407], [3.48992698299602E-08, 2.50587256484778E-08, 4.06384245060269E-08, -1.40954856587417E-13, -4.85001741303822E-09, -6.27354470289264E-14]),
    ("index_Link1", 0.00458483524788528, [-0.000683355914575133, 0.00480779595160377, 0.0243017678581129], [7.10362351117315E-07, 7.2026634008211E-07, 1.38653484523034E-07, 9.32232025827648E-12, 9.3530763161132E-09, 1.54252194254467E-10]),
    ("index_Link2", 0.00240942424543446, [0.00281619330244812, 0.00381383184692347, 0.0165996182183856], [2.38084076321758E-07, 1.83480042446789E-07, 9.81871447808043E-08, -7.16794249475409E-12, -1.15502254761236E-08, 5.62453391231342E-12]),
    ("index_Link3", 0.00356223440756339, [-0.00677506648331382, 0.00520857447698495, 0.00971673970841427], [2.41702010826938E-07, 2.43605815950697E-07, 1.21622579392247E-07, -5.73074148827138E-12, 3.31881653745547E-08, 3.73346320200855E-12]),
    ("index_Link4", 1.57079632679489E-06, [1.88221978281167E-09, -0.000999999999998197, -1.53765888910584E-14], [6.21773546021469E-13, 1.96349540850869E-13, 6.21773546022976E-13, 8.00741478540678E-19, 1.22808373760624E-29, -6.52465148254322E-24]),
    ("middle_Link0", 0.000858838603161935, [0.00582427468937505, 5.60656395559578E-07, 0.00224749643439595], [3.4899270025391E-08, 2.50587259127697E-08, 4.06384246311439E-08, -1.21073498698247E-13, -4.85001786500724E-09, -7.65837062795531E-14]),
    ("middle_Link1", 0.00458483752917026, [-0.000683357717291517, 0.00480779481168012, 0.024301773306106], [7.10362846233519E-07, 7.20266830372008E-07, 1.38653515053436E-07, 9.34572253105422E-12, 9.35317403724479E-09, 1.54168199233612E-10]),
    ("middle_Link2", 0.00240942424543835, [0.00281619330244477, 0.00381383184691594, 0.0165996182183642], [2.38084075700044E-07, 1.83480041888284E-07, 9.8187144844173E-08, -7.16794259047487E-12, -1.15502251455208E-08, 5.6245336012395E-12]),
    ("middle_Link3", 0.00356223461933983, [-0.00677506745733072, 0.00520857432498567, 0.00971674194247016], [2.41702030721187E-07, 2.43605860579951E-07, 1.21622592125025E-07, -5.73161074269106E-12, 3.31881874512611E-08, 3.72267732360627E-12]),
    ("middle_Link4", 1.57079632679489E-06, [1.88221978281167E-09, -0.000999999999998197, -1.53765888910584E-14], [6.21773546021469E-13, 1.96349540850869E-13, 6.21773546022976E-13, 8.00741478610988E-19, 1.2282340926068E-29, -6.52548378122148E-24]),
    ("ring_Link0", 0.000858838603161936, [0.00582427468937507, 5.60656395504067E-07, 0.00224749643439601], [3.48992700253911E-08, 2.50587259127699E-08, 4.0638424631144E-08, -1.21073498738629E-13, -4.85001786500725E-09, -7.65837063803544E-14]),
    ("ring_Link1", 0.00458483722148334, [-0.000683358318393827, 0.0048077950536014, 0.0243017723141481], [7.10362743671974E-07, 7.20266705889107E-07, 1.38653492039942E-07, 9.34947184823574E-12, 9.35323619268588E-09, 1.54175118399794E-10]),
    ("ring_Link2", 0.00240942424543208, [0.00281619330245143, 0.00381383184692152, 0.0165996182184017], [2.38084074803434E-07, 1.83480040851795E-07, 9.81871447040778E-08, -7.16794254610578E-12, -1.15502250134732E-08, 5.62453383813714E-12]),
    ("ring_Link3", 0.00356224087432475, [-0.00677505902660809, 0.00520857164246757, 0.00971671903636773], [2.4170216452609E-07, 2.43606043401954E-07, 1.21622656355832E-07, -5.69680408157273E-12, 3.31883071764751E-08, 3.64382773947614E-12]),
    ("ring_Link4", 1.57079632679489E-06, [1.88221977934222E-09, -0.000999999999998225, -1.53765888910584E-14], [6.21773546021469E-13, 1.96349540850869E-13, 6.21773546022976E-13, 8.00741478549953E-19, 1.22804709224714E-29, -6.52449275411388E-24]),
    ("little_Link0", 0.000858838601128306, [0.00582427470510147, 5.60667605370435E-07, 0.00224749650965381], [3.48992698304468E-08, 2.50587256480258E-08, 4.06384245059924E-08, -1.21006307549431E-13, -4.85001741294204E-09, -7.64517074797356E-14]),
    ("little_Link1", 0.00458483722148321, [-0.000683358318394525, 0.00480779505361396, 0.0243017723141432], [7.10362743708158E-07, 7.20266710581344E-07, 1.3865349669603E-07, 9.34947196941945E-12, 9.35323595443093E-09, 1.54175118354606E-10]),
    ("little_Link2", 0.00240942424544181, [0.00281619330244208, 0.00381383184691882, 0.0165996182183428], [2.3808407526343E-07, 1.83480041333043E-07, 9.81871447257061E-08, -7.16794250733563E-12, -1.1550225067878E-08, 5.62453376024316E-12]),
    ("little_Link3", 0.00356224402551602, [-0.00677506040423783, 0.00520857144001198, 0.00971672722898123], [2.41702539339338E-07, 2.4360638310237E-07, 1.21622671153383E-07, -5.71262968317265E-12, 3.31883161328461E-08, 3.64198152666006E-12]),
    ("little_Link4", 1.57079632679489E-06, [1.88221978281167E-09, -0.000999999999998211, -1.53488333154428E-14], [6.21773546021469E-13, 1.96349540850869E-13, 6.21773546022976E-13, 8.00741478549952E-19, 1.22814444842727E-29, -6.5249857565379E-24]),
];
/// LS `isaac_gym_urdf/l20/right`: the L20 right hand (origins as the L20_8; every joint revolute).
#[rustfmt::skip]
const L20_RIGHT: &[L20Row] = &[
    ("thumb_joint0", [1.0, 0.0, 0.0], -0.297, 0.683, None),
    ("thumb_joint1", [0.0, 0.0, -1.0], 0.0, 1.78, None),
    ("thumb_joint2", [1.0, 0.0, 0.0], 0.00, 0.87, None),
    ("thumb_joint3", [1.0, 0.0, 0.0], 0.0, 1.29, None),
    ("thumb_joint4", [1.0, 0.0, 0.0], 0.0, 1.29, Some(("thumb_joint3", 1.0))),
    ("index_joint0", [1.0, 0.0, 0.0], -0.26, 0.26, None),
    ("index_joint1", [0.0, 1.0, 0.0], 0.0, 1.4, None),
    ("index_joint2", [0.0, 1.0, 0.0], 0.0, 1.08, None),
    ("index_joint3", [0.0, 1.0, 0.0], 0.0, 1.15, Some(("index_joint2", 1.06399))),
    ("middle_joint0", [1.0, 0.0, 0.0], -0.26, 0.26, None),
    ("middle_joint1", [0.0, 1.0, 0.0], 0.0, 1.4, None),
    ("middle_joint2", [0.0, 1.0, 0.0], 0.0, 1.08, None),
    ("middle_joint3", [0.0, 1.0, 0.0], 0.0, 1.15, Some(("middle_joint2", 1.06399))),
    ("ring_joint0", [1.0, 0.0, 0.0], -0.26, 0.26, None),
    ("ring_joint1", [0.0, 1.0, 0.0], 0.0, 1.4, None),
    ("ring_joint2", [0.0, 1.0, 0.0], 0.0, 1.08, None),
    ("ring_joint3", [0.0, 1.0, 0.0], 0.0, 1.15, Some(("ring_joint2", 1.06399))),
    ("little_joint0", [1.0, 0.0, 0.0], -0.26, 0.26, None),
    ("little_joint1", [0.0, 1.0, 0.0], 0.0, 1.4, None),
    ("little_joint2", [0.0, 1.0, 0.0], 0.0, 1.08, None),
    ("little_joint3", [0.0, 1.0, 0.0], 0.0, 1.15, Some(("little_joint2", 1.06399))),
];

/// SignBot's DoF order of one hand (Isaac Gym and Pinocchio agree: children sorted by name, depth
/// first).
const DOF_ORDER: [&str; 15] = [
    "index_joint1",
    "index_joint2",
    "index_joint3",
    "little_joint1",
    "little_joint2",
    "little_joint3",
    "middle_joint1",
    "middle_joint2",
    "middle_joint3",
    "ring_joint1",
    "ring_joint2",
    "ring_joint3",
    "thumb_joint1",
    "thumb_joint3",
    "thumb_joint4",
];

/// SignBot's retargeting tip links, thumb to little.
const TIPS: [&str; 5] = [
    "thumb_Link5",
    "index_Link4",
    "middle_Link4",
    "ring_Link4",
    "little_Link4",
];

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tolerance {tol})"
    );
}

fn assert_vec_close(what: &str, got: &Vector3<f64>, want: [f64; 3], tol: f64) {
    for k in 0..3 {
        assert_close(&format!("{what}[{k}]"), got[k], want[k], tol);
    }
}

fn check_joints(m: &RobotModel, table: &[Row]) {
    assert_eq!(m.joints().len(), table.len(), "joint count");
    for row in table {
        let j = &m.joints()[m
            .joint_id(row.name)
            .unwrap_or_else(|| panic!("{}", row.name))];
        assert_eq!(m.links()[j.parent_link].name, row.parent, "{}", row.name);
        assert_eq!(m.links()[j.child_link].name, row.child, "{}", row.name);
        assert_eq!(
            j.origin.translation,
            Vector3::from(row.xyz),
            "{} xyz",
            row.name
        );
        let r = Se3::from_xyz_rpy(row.xyz, row.rpy).rotation;
        assert!((j.origin.rotation - r).amax() < 1e-15, "{} rpy", row.name);
        match row.limits {
            Some((lower, upper, effort, velocity)) => {
                assert_eq!(j.kind, JointKind::Revolute, "{}", row.name);
                assert_eq!(j.axis, Vector3::from(row.axis), "{} axis", row.name);
                assert_eq!(
                    (
                        j.limits.lower,
                        j.limits.upper,
                        j.limits.effort,
                        j.limits.velocity
                    ),
                    (lower, upper, effort, velocity),
                    "{} limits",
                    row.name
                );
                assert!(j.mimic.is_none());
            }
            None => assert_eq!(j.kind, JointKind::Fixed, "{}", row.name),
        }
    }
}

fn check_inertials(m: &RobotModel, table: &[InertialRow]) {
    assert_eq!(m.links().len(), table.len(), "link count");
    for (name, mass, com, i) in table {
        let l = &m.links()[m.link_id(name).unwrap_or_else(|| panic!("no link {name}"))];
        assert_eq!(l.inertial.mass, *mass, "{name} mass");
        assert_eq!(l.inertial.origin.translation, Vector3::from(*com), "{name}");
        assert_eq!(l.inertial.origin.rotation, Matrix3::identity(), "{name}");
        let [ixx, iyy, izz, ixy, ixz, iyz] = *i;
        let want = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        assert_eq!(l.inertial.inertia, want, "{name} inertia");
    }
}

/// Palm-frame position of `link` at `q` (the palm `base_link` is the fixed root).
fn tip(m: &RobotModel, q: &[f64], link: &str) -> Vector3<f64> {
    let mut data = m.data();
    kinematics::forward_kinematics(m, &mut data, q).expect("fk");
    kinematics::link_pose(
        m,
        &data,
        m.link_id(link).unwrap_or_else(|| panic!("{link}")),
    )
    .translation
}

fn config(m: &RobotModel, values: &[(&str, f64)]) -> Vec<f64> {
    let mut q = vec![0.0; m.nq()];
    for (name, v) in values {
        q[m.dof_id(name).unwrap_or_else(|| panic!("{name} is no DoF"))] = *v;
    }
    q
}

fn total_mass(urdf: &str) -> f64 {
    // A floating base counts the palm too.
    RobotModel::from_urdf_str(urdf, BaseJoint::Floating)
        .expect("valid")
        .total_mass()
}

#[test]
fn l20_8_right_matches_the_tables() {
    let m = load(RIGHT);
    assert_eq!(m.dof(), 15);
    assert_eq!(m.dof_names().collect::<Vec<_>>(), DOF_ORDER);
    assert!(!m.has_mimic());
    check_joints(&m, L20_8_RIGHT);
    check_inertials(&m, INERTIALS_RIGHT);
    assert_eq!(m.links()[0].name, "base_link", "the palm is the root");
    assert_close("mass", total_mass(RIGHT), 0.2055, 5e-5);
}

#[test]
fn l20_8_left_matches_the_tables() {
    let m = load(LEFT);
    assert_eq!(m.dof(), 15);
    assert_eq!(m.dof_names().collect::<Vec<_>>(), DOF_ORDER);
    check_joints(&m, L20_8_LEFT);
    check_inertials(&m, INERTIALS_LEFT);
    assert_close("mass", total_mass(LEFT), 0.1987, 5e-5);
}

#[test]
fn right_fingertips_match_linker_hand_md() {
    let m = load(RIGHT);
    // Pinocchio forward kinematics of LS `linker_hand_l20_8_right.urdf`, all joints 0 (5 digits).
    let zero: [[f64; 3]; 5] = [
        [0.02313, 0.14328, 0.11301],
        [-0.02349, 0.02725, 0.25476],
        [-0.02823, 0.00565, 0.25925],
        [-0.02592, -0.01595, 0.25476],
        [-0.02230, -0.03755, 0.24576],
    ];
    let q = vec![0.0; 15];
    for (link, want) in TIPS.iter().zip(zero) {
        assert_vec_close(link, &tip(&m, &q, link), want, 5e-6);
    }
    // Mid-range pose: fingers 0.785, thumb_joint1 -0.785, thumb_joint3/4 0.785 (4 digits).
    let mut q = vec![0.785; 15];
    q[m.dof_id("thumb_joint1").unwrap()] = -0.785;
    let mid: [[f64; 3]; 5] = [
        [0.0735, 0.0497, 0.1619],
        [0.0726, 0.0273, 0.1721],
        [0.0679, 0.0057, 0.1766],
        [0.0702, -0.0159, 0.1721],
        [0.0738, -0.0375, 0.1631],
    ];
    for (link, want) in TIPS.iter().zip(mid) {
        assert_vec_close(link, &tip(&m, &q, link), want, 5e-5);
    }
    // Single-joint checks.
    let single: [(&str, f64, &str, [f64; 3]); 3] = [
        ("index_joint1", 1.0, "index_Link4", [0.0651, 0.0273, 0.2159]),
        (
            "thumb_joint1",
            -1.0,
            "thumb_Link5",
            [0.1323, 0.0709, 0.1301],
        ),
        ("thumb_joint3", 1.0, "thumb_Link5", [0.0231, 0.0958, 0.1547]),
    ];
    for (joint, v, link, want) in single {
        let q = config(&m, &[(joint, v)]);
        assert_vec_close(
            &format!("{link} at {joint} = {v}"),
            &tip(&m, &q, link),
            want,
            5e-5,
        );
    }
}

#[test]
fn left_hand_is_nearly_the_mirror_of_the_right() {
    // LinkerBot's left model is its own CAD, not a mirrored right: at the zero pose the thumb tip
    // is the mirror image (to 0.001 mm), the four finger tips sit 2.0 mm off it (+y of the palm).
    let (r, l) = (load(RIGHT), load(LEFT));
    let q = vec![0.0; 15];
    for link in TIPS {
        let a = tip(&r, &q, link);
        let b = tip(&l, &q, link);
        let mirrored = Vector3::new(a.x, -a.y, a.z);
        assert_close(&format!("{link} x"), b.x, mirrored.x, 1e-6);
        assert_close(&format!("{link} z"), b.z, mirrored.z, 1e-6);
        let dy = if link == "thumb_Link5" { 0.0 } else { 0.002 };
        assert_close(&format!("{link} y"), b.y - mirrored.y, dy, 1e-6);
    }
    // Mirrored ranges on the same axes (x and z axes flip, y axes keep their range).
    for name in DOF_ORDER {
        let jr = &r.joints()[r.joint_id(name).unwrap()];
        let jl = &l.joints()[l.joint_id(name).unwrap()];
        assert_eq!(jr.axis, jl.axis, "{name}");
        let want = if jr.axis.y != 0.0 {
            (jr.limits.lower, jr.limits.upper)
        } else {
            (-jr.limits.upper, -jr.limits.lower)
        };
        assert_eq!((jl.limits.lower, jl.limits.upper), want, "{name}");
    }
}

#[test]
fn l20_has_16_dof_and_the_published_mimic_joints() {
    let m = load(L20);
    assert!(m.has_mimic());
    let expected: Vec<&str> = L20_RIGHT
        .iter()
        .filter(|r| r.4.is_none())
        .map(|r| r.0)
        .collect();
    // Canonical order: fingers index, little, middle, ring, then the thumb (children by name).
    let mut sorted = expected.clone();
    sorted.sort_unstable();
    assert_eq!(m.dof(), 16);
    assert_eq!(m.dof_names().collect::<Vec<_>>(), sorted);
    for (name, axis, lower, upper, mimic) in L20_RIGHT {
        let j = &m.joints()[m.joint_id(name).unwrap_or_else(|| panic!("{name}"))];
        assert_eq!(j.kind, JointKind::Revolute, "{name}");
        assert_eq!(j.axis, Vector3::from(*axis), "{name} axis");
        assert_eq!((j.limits.lower, j.limits.upper), (*lower, *upper), "{name}");
        assert_eq!((j.limits.effort, j.limits.velocity), (100.0, 1.0), "{name}");
        match mimic {
            Some((source, multiplier)) => {
                let mm = j.mimic.unwrap_or_else(|| panic!("{name} is a mimic joint"));
                assert_eq!(m.joints()[mm.source].name, *source, "{name} source");
                assert_eq!((mm.multiplier, mm.offset), (*multiplier, 0.0), "{name}");
                assert_eq!(j.dof, None, "{name} takes no DoF");
            }
            None => assert!(j.mimic.is_none() && j.dof.is_some(), "{name}"),
        }
    }
    // The L20 and the L20_8 share every joint origin (LS files).
    let l20_8 = load(RIGHT);
    for j in m.joints() {
        let k = &l20_8.joints()[l20_8.joint_id(&j.name).unwrap()];
        assert_eq!(j.origin, k.origin, "{}", j.name);
    }
    assert_close("mass", total_mass(L20), 0.2055, 5e-5);
}

#[test]
fn l20_mimic_kinematics_equal_the_l20_8_with_coupled_joints() {
    let (l20, l20_8) = (load(L20), load(RIGHT));
    let (flex, pip, thumb_yaw, thumb) = (0.9, 0.7, 1.1, 0.8);
    let mut a = vec![("thumb_joint1", thumb_yaw), ("thumb_joint3", thumb)];
    let mut b = vec![
        // The L20_8 turns thumb_joint1 about +z, the L20 about -z.
        ("thumb_joint1", -thumb_yaw),
        ("thumb_joint3", thumb),
        ("thumb_joint4", thumb),
    ];
    let names: Vec<(String, String, String)> = ["index", "middle", "ring", "little"]
        .iter()
        .map(|f| {
            (
                format!("{f}_joint1"),
                format!("{f}_joint2"),
                format!("{f}_joint3"),
            )
        })
        .collect();
    for (j1, j2, j3) in &names {
        a.push((j1.as_str(), flex));
        a.push((j2.as_str(), pip));
        b.push((j1.as_str(), flex));
        b.push((j2.as_str(), pip));
        b.push((j3.as_str(), 1.06399 * pip));
    }
    let (qa, qb) = (config(&l20, &a), config(&l20_8, &b));
    for link in TIPS {
        let d = (tip(&l20, &qa, link) - tip(&l20_8, &qb, link)).amax();
        assert!(d < 1e-12, "{link}: {d}");
    }
}
