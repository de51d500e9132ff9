// Unity conversion against hand-worked matrices (docs/protocol.md section 6).
using System;

namespace EasyReg.Client.Tests
{
    public static partial class SelfTest
    {
        static readonly double H = Math.Sqrt(0.5);   // sin 45° = cos 45°

        static void UnityChecks()
        {
            // Case 1. Identity with the y flip on both sides: S·I·S = I, t = 0.
            //   position (0, 0, 0) m, quaternion (x, y, z, w) = (0, 0, 0, 1).
            UnityTransform u = UnityPose.Convert(RigidPose.Identity, Frames.AhatCamera, Frames.AhatCamera);
            NearVec("unity identity y/y position", u.PositionM, Vec3d.Zero, 1e-15);
            NearQuat("unity identity y/y quaternion", u.Rotation, Quatd.Identity, 1e-15);

            // Case 2. R = Rz(90°) about the camera's z, t = (10, 20, 30) mm, y flip both sides.
            //   R = [0 −1 0; 1 0 0; 0 0 1].  (S R S)_ij = s_i R_ij s_j with s = (1, −1, 1):
            //   R01 = −1 gets s0·s1 = −1 → +1;  R10 = 1 gets s1·s0 = −1 → −1;  R22 = 1 stays.
            //   R_u = [0 1 0; −1 0 0; 0 0 1] = Rz(−90°), whose quaternion is
            //   (0, 0, −sin 45°, cos 45°) = (0, 0, −0.7071, 0.7071).
            //   (The doc's rule for a y flip: Rz(90°) = (0, 0, 0.7071, 0.7071) → (−x, y, −z, w) agrees.)
            //   t_u = 0.001·(10, −20, 30) = (0.01, −0.02, 0.03) m.
            var rz90 = new RigidPose(0, -1, 0, 1, 0, 0, 0, 0, 1, 10, 20, 30);
            u = UnityPose.Convert(rz90, Flip.Y, Flip.Y);
            NearVec("unity Rz90 y/y position (0.01,-0.02,0.03) m", u.PositionM, new Vec3d(0.01, -0.02, 0.03), 1e-15);
            NearArray("unity Rz90 y/y R_u = [0 1 0; -1 0 0; 0 0 1]", u.RotationMatrix, new double[] { 0, 1, 0, -1, 0, 0, 0, 0, 1 }, 0);
            NearQuat("unity Rz90 y/y quaternion (0,0,-0.7071,0.7071)", u.Rotation, new Quatd(0, 0, -H, H), 1e-15);

            // Case 3. World-locked: S_A = z flip (Windows Perception), S_B = x flip (importer),
            //   R = Ry(90°) about world y = [0 0 1; 0 1 0; −1 0 0], t = (100, 200, 300) mm.
            //   a = (1, 1, −1), b = (−1, 1, 1); (R_u)_ij = a_i R_ij b_j:
            //   R02 = 1: a0·b2 = 1 → 1;  R11 = 1: a1·b1 = 1 → 1;  R20 = −1: a2·b0 = (−1)(−1) = 1 → −1.
            //   R_u = [0 0 1; 0 1 0; −1 0 0] = Ry(90°) again: quaternion (0, 0.7071, 0, 0.7071).
            //   t_u = 0.001·(100, 200, −300) = (0.1, 0.2, −0.3) m.
            //   Check by a point: model x axis p_B = (1, 0, 0) mm. Right-handed world: R p = (0, 0, −1);
            //   in Unity S_A → (0, 0, 1). Unity side: the mesh vertex is S_B p = (−1, 0, 0), and
            //   R_u·(−1, 0, 0) = (0, 0, 1). Same point.
            var ry90 = new RigidPose(0, 0, 1, 0, 1, 0, -1, 0, 0, 100, 200, 300);
            u = UnityPose.Convert(ry90, Frames.WindowsPerception, Frames.XNegatingImporter);
            NearVec("unity world-locked Ry90 z/x position (0.1,0.2,-0.3) m", u.PositionM, new Vec3d(0.1, 0.2, -0.3), 1e-15);
            Vec3d u3Position = u.PositionM;
            NearArray("unity world-locked Ry90 z/x R_u = [0 0 1; 0 1 0; -1 0 0]", u.RotationMatrix, new double[] { 0, 0, 1, 0, 1, 0, -1, 0, 0 }, 0);
            NearQuat("unity world-locked Ry90 z/x quaternion (0,0.7071,0,0.7071)", u.Rotation, new Quatd(0, H, 0, H), 1e-15);

            // Case 4. Same flips, R = Rx(90°) = [1 0 0; 0 0 −1; 0 1 0]:
            //   R00 = 1: a0·b0 = −1 → −1;  R12 = −1: a1·b2 = 1 → −1;  R21 = 1: a2·b1 = −1 → −1.
            //   R_u = [−1 0 0; 0 0 −1; 0 −1 0] = 2nnᵀ − I with n = (0, 1, −1)/√2: a half turn about n,
            //   quaternion ±(0, 0.7071, −0.7071, 0) (w = 0 exercises the non-trace branch).
            var rx90 = new RigidPose(1, 0, 0, 0, 0, -1, 0, 1, 0, 0, 0, 0);
            u = UnityPose.Convert(rx90, Flip.Z, Flip.X);
            NearArray("unity Rx90 z/x R_u = [-1 0 0; 0 0 -1; 0 -1 0]", u.RotationMatrix, new double[] { -1, 0, 0, 0, 0, -1, 0, -1, 0 }, 0);
            NearQuat("unity Rx90 z/x quaternion ±(0,0.7071,-0.7071,0)", u.Rotation, new Quatd(0, H, -H, 0), 1e-15);

            // Every flip pair on random poses: the quaternion's STANDARD matrix is S_A·R·S_B, and a
            // model point lands where the right-handed pose puts it: S_A(R p + t)/1000 = R_u (S_B p/1000) + t_u.
            var rng = new Random(7);
            double worstMatrix = 0, worstPoint = 0, worstDoc = 0;
            for (int trial = 0; trial < 200; trial++)
            {
                RigidPose T = RandomPose(rng);
                var p = new Vec3d(rng.NextDouble() * 100 - 50, rng.NextDouble() * 100 - 50, rng.NextDouble() * 100 - 50);
                foreach (Flip fa in new[] { Flip.X, Flip.Y, Flip.Z })
                    foreach (Flip fb in new[] { Flip.X, Flip.Y, Flip.Z })
                    {
                        Vec3d a = UnityPose.Signs(fa), b = UnityPose.Signs(fb);
                        UnityTransform t = UnityPose.Convert(T, fa, fb);
                        double[] expected = MatMul(MatMul(Diag(a), T.Rotation()), Diag(b));
                        double[] fromQ = t.Rotation.ToRotationMatrix();
                        for (int i = 0; i < 9; i++) worstMatrix = Math.Max(worstMatrix, Math.Abs(fromQ[i] - expected[i]));
                        Vec3d world = 0.001 * Vec3d.Scale(a, T.TransformPoint(p));
                        Vec3d unity = t.Rotation.Rotate(0.001 * Vec3d.Scale(b, p)) + t.PositionM;
                        worstPoint = Math.Max(worstPoint, (world - unity).Length);
                        if (fa == fb)
                        {
                            // The doc's shortcut: keep w and the flipped axis' component, negate the other two.
                            Quatd q = T.ToQuaternion();
                            Quatd rule = fa == Flip.X ? new Quatd(q.X, -q.Y, -q.Z, q.W) : fa == Flip.Y ? new Quatd(-q.X, q.Y, -q.Z, q.W) : new Quatd(-q.X, -q.Y, q.Z, q.W);
                            worstDoc = Math.Max(worstDoc, Quatd.AngleBetween(rule, t.Rotation));
                        }
                    }
            }
            Check("unity 1800 random poses x 9 flip pairs: quaternion's standard matrix = S_A R S_B", worstMatrix < 1e-12, "worst " + F(worstMatrix));
            Check("unity random poses: model points land on the right-handed pose's points", worstPoint < 1e-12, "worst " + F(worstPoint) + " m");
            Check("unity same flip both sides matches the doc's quaternion rule", worstDoc < 1e-7, "worst " + F(worstDoc) + " rad");

            // Velocity, z flip (world-locked): v = (10, 20, 30) mm/s → 0.001·(10, 20, −30) = (0.01, 0.02, −0.03) m/s;
            //   ω = (1, 2, 3) deg/s → −S_A ω = −(1, 2, −3) = (−1, −2, 3) deg/s.
            //   Why the sign: a turn about world z keeps its matrix under S = diag(1,1,−1)
            //   (S Rz(θ) S = Rz(θ), its entries R01/R10 get s0·s1 = +1), so ω_z stays; a turn about x
            //   becomes Rx(−θ) (R12/R21 get s1·s2 = −1), so ω_x flips: exactly −S·ω.
            Vec3d vu, wu;
            UnityPose.ConvertVelocity(new Vec3d(10, 20, 30), new Vec3d(1, 2, 3), Flip.Z, out vu, out wu);
            NearVec("unity velocity z flip: (0.01,0.02,-0.03) m/s", vu, new Vec3d(0.01, 0.02, -0.03), 1e-15);
            NearVec("unity angular velocity z flip: (-1,-2,3) deg/s", wu, new Vec3d(-1, -2, 3), 0);
            double worstOmega = 0;
            foreach (Flip f in new[] { Flip.X, Flip.Y, Flip.Z })
            {
                var w = new Vec3d(30, -45, 60);
                UnityPose.ConvertVelocity(Vec3d.Zero, w, f, out vu, out wu);
                double[] right = MatMul(MatMul(Diag(UnityPose.Signs(f)), Rodrigues(w * (Math.PI / 180 * 0.1))), Diag(UnityPose.Signs(f)));
                double[] left = Rodrigues(wu * (Math.PI / 180 * 0.1));
                for (int i = 0; i < 9; i++) worstOmega = Math.Max(worstOmega, Math.Abs(right[i] - left[i]));
            }
            Check("unity Exp(w_u dt) = S Exp(w dt) S for every flip", worstOmega < 1e-14, "worst " + F(worstOmega));

            Throws<ArgumentException>("unity flip with two -1 (a reflection) is refused", () => UnityPose.ToFlip(new Vec3d(1, -1, -1)));
            Throws<ArgumentException>("unity flip with no -1 is refused", () => UnityPose.ToFlip(new Vec3d(1, 1, 1)));
            Throws<ArgumentException>("unity flip entries other than +-1 are refused", () => UnityPose.ToFlip(new Vec3d(1, 0.5, -1)));
            Throws<ArgumentException>("unity Convert with signs (-1,-1,1) is refused", () => UnityPose.Convert(RigidPose.Identity, new Vec3d(-1, -1, 1), new Vec3d(1, -1, 1)));
            NearVec("unity Convert with sign vectors = with Flip", UnityPose.Convert(ry90, new Vec3d(1, 1, -1), new Vec3d(-1, 1, 1)).PositionM, u3Position, 0);
        }
    }
}
