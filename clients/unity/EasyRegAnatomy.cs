// Sample: shows the tracked anatomy world-locked in a Unity (HoloLens 2) app, as an EasyREG
// viewer. Everything protocol- or maths-related lives in the EasyReg.Client library
// (clients/csharp/EasyReg.Client/*.cs, added to the project as source); this only wires it to
// a GameObject. Assumes T_world_rig was expressed in the SpatialCoordinateSystem of Unity's
// world origin, so T_world_model is in Unity's world (docs/protocol.md section 6), and that
// the model mesh was imported in metres.
using EasyReg.Client;
using UnityEngine;
using UnityEngine.UI;

public sealed class EasyRegAnatomy : MonoBehaviour
{
    public enum StaleDisplay { Hide, Grey }

    [Header("Server")]
    [SerializeField] string host = "192.168.0.10";
    [SerializeField] int port = 9100;
    [SerializeField] string token = "";

    [Header("Model")]
    [Tooltip("The anatomy mesh, imported in metres (scale 0.001 for an mm export).")]
    [SerializeField] GameObject model;
    [Tooltip("The axis your mesh importer negated (Unity's importers usually negate x: check one vertex).")]
    [SerializeField] Flip importerFlip = Frames.XNegatingImporter;
    [SerializeField] StaleDisplay whenStale = StaleDisplay.Grey;
    [SerializeField] Color staleColor = new Color(0.5f, 0.5f, 0.5f, 0.6f);
    [Tooltip("Predict this far past the current time (s), e.g. to the display's photon time.")]
    [SerializeField] float predictAheadS = 0f;

    [Header("Optional UI")]
    [SerializeField] Text statusText;

    EasyRegSession session;
    readonly DisplayPosePredictor predictor = new DisplayPosePredictor();
    PoseMessage lastPose;
    string connection = "connecting";
    Renderer[] renderers;
    MaterialPropertyBlock greyBlock;
    bool greyed;

    void OnEnable()
    {
        if (model != null) renderers = model.GetComponentsInChildren<Renderer>(true);
        greyBlock = new MaterialPropertyBlock();
        greyBlock.SetColor("_Color", staleColor);       // built-in pipeline
        greyBlock.SetColor("_BaseColor", staleColor);   // URP / MRTK shaders
        predictor.Reset();
        session = new EasyRegSession(new SessionOptions
        {
            Host = host, Port = port, Token = token,
            Role = SessionRole.Viewer,
            Device = SystemInfo.deviceName, App = Application.productName + " " + Application.version,
            DeliverOnCallerThread = true,   // handlers below run in Update, on Unity's main thread
        });
        session.Welcomed += w => connection = "connected to " + w.ServerName + " (" + w.Model + ")";
        session.PoseReceived += OnPose;
        session.ErrorReceived += e => connection = "server: " + e.CodeName + " " + e.Text;
        session.Disconnected += d =>
        {
            connection = (d.WillReconnect ? "reconnecting: " : "disconnected: ") + d.Reason;
            predictor.Reset();   // a new session starts from SEARCHING; its world may have changed
        };
        session.Start();
    }

    void OnDisable()
    {
        if (session != null) session.Dispose();
        session = null;
    }

    void OnPose(PoseMessage m)
    {
        lastPose = m;
        predictor.Add(m);
    }

    void Update()
    {
        if (session == null) return;
        session.Poll();

        // The POSE's host ticks are the headset's QPC clock; on the same HoloLens so is Stopwatch.
        long now = DisplayPosePredictor.NowHostTicks() + (long)(predictAheadS * 1e7);
        DisplayPose d = predictor.Predict(now);
        // World-locked display needs T_world_model: a camera-relative pose cannot be placed here.
        bool placeable = d.HasPose && d.IsWorld;
        if (placeable && model != null)
        {
            UnityTransform u = UnityPose.Convert(d.Pose, Frames.WindowsPerception, importerFlip);
            model.transform.SetPositionAndRotation(
                new Vector3((float)u.PositionM.X, (float)u.PositionM.Y, (float)u.PositionM.Z),
                new Quaternion((float)u.Rotation.X, (float)u.Rotation.Y, (float)u.Rotation.Z, (float)u.Rotation.W));
        }
        ShowFreshness(placeable, d.Stale);
        if (statusText != null) statusText.text = Describe(d);
    }

    // Renderers are toggled rather than the GameObject, so this script may sit on the model itself.
    void ShowFreshness(bool placeable, bool stale)
    {
        if (renderers == null) return;
        bool visible = placeable && !(stale && whenStale == StaleDisplay.Hide);
        bool grey = visible && stale;
        foreach (Renderer r in renderers)
        {
            if (r.enabled != visible) r.enabled = visible;
            if (grey != greyed) r.SetPropertyBlock(grey ? greyBlock : null);
        }
        greyed = grey;
    }

    string Describe(DisplayPose d)
    {
        string s = connection;
        if (lastPose != null)
        {
            s += "\n" + TrackingStates.Name(lastPose.State);
            if (lastPose.State != TrackingState.Tracking) s += " (" + lastPose.ReasonName + ")";
            if (lastPose.PoseValid)
                s += string.Format("  RMSE {0:F2} mm  inliers {1:F0} %", lastPose.RmseMm, 100f * lastPose.InlierFraction);
        }
        if (d.HasPose) s += string.Format("\npose age {0:F0} ms{1}", 1000 * d.AgeS, d.Stale ? " (stale)" : "");
        return s;
    }

    /// <summary>For a UI button: run global registration on the next frame.</summary>
    public void RegisterNow()
    {
        if (session != null) session.SendCommand(Command.RegisterNow);
    }

    /// <summary>For a UI button: forget the pose; the server registers again.</summary>
    public void ResetTracking()
    {
        if (session != null) session.SendCommand(Command.Reset);
    }
}
