// Headless check that the class path `make spy` uses resolves: lcm-spy's
// classes and their chart library load, and lcm-spy's own type database finds
// every contactd type by fingerprint (what it needs to decode our channels).
// Run: java -Djava.awt.headless=true -cp <spy class path> tools/spy/SpyCheck.java
import java.lang.reflect.Method;

public class SpyCheck {
    public static void main(String[] args) throws Exception {
        ClassLoader cl = SpyCheck.class.getClassLoader();
        int failures = 0;
        // Loading the viewer classes and asking for their members resolves the
        // types their signatures and fields name (the jchart2d ones included).
        for (String n : new String[] { "lcm.spy.Spy", "lcm.spy.ChartData", "lcm.spy.ObjectPanel",
                                       "info.monitorenter.gui.chart.Chart2D" }) {
            try {
                Class<?> c = Class.forName(n, false, cl);
                c.getDeclaredFields();
                c.getDeclaredMethods();
                System.out.println("ok:   " + n);
            } catch (Throwable t) {
                System.out.println("FAIL: " + n + ": " + t);
                failures++;
            }
        }
        lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
        String[] types = args.length > 0 ? args : new String[] {
            "ack_t", "command_t", "contact_t", "contacts_t", "residual_t", "status_t" };
        for (String t : types) {
            try {
                Class<?> c = Class.forName("contactd." + t, true, cl);
                long fp = c.getField("LCM_FINGERPRINT").getLong(null);
                Class<?> found = db.getClassByFingerprint(fp);
                if (found != c) {
                    System.out.println("FAIL: contactd." + t + ": lcm-spy's type database does not know it");
                    failures++;
                    continue;
                }
                // encode a default message and decode it back through the constructor lcm-spy uses
                Object m = c.getConstructor().newInstance();
                for (java.lang.reflect.Field f : c.getFields()) {
                    if (f.getType() == String.class) f.set(m, "");
                    if (f.getType().isArray() && f.getType().getComponentType() == String.class)
                        f.set(m, new String[0]);
                }
                java.io.ByteArrayOutputStream bos = new java.io.ByteArrayOutputStream();
                Method enc = c.getMethod("encode", java.io.DataOutput.class);
                enc.invoke(m, new java.io.DataOutputStream(bos));
                Object back = c.getConstructor(byte[].class).newInstance((Object) bos.toByteArray());
                System.out.println("ok:   contactd." + t + " (fingerprint " + Long.toHexString(fp) + ", "
                                   + bos.size() + "-byte round trip, " + back.getClass().getName() + ")");
            } catch (Throwable e) {
                System.out.println("FAIL: contactd." + t + ": " + e);
                failures++;
            }
        }
        System.out.println("spy class path: " + failures + " failures");
        System.exit(failures == 0 ? 0 : 1);
    }
}
