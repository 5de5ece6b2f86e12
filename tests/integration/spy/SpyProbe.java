// Starts lcm-spy (lcm.spy.Spy, its arguments passed on) and, on each line read
// from stdin, prints its channel table as lcm-spy shows it: one line
// "SPY-COLUMNS\t<names>" and per row "SPY-ROW\t<cells>". "quit" exits. The
// test reads what a person would read off the window, without OCR.
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.io.BufferedReader;
import java.io.InputStreamReader;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
  public static void main(String[] args) throws Exception {
    new Thread(() -> {
      try {
        lcm.spy.Spy.main(args);
      } catch (Exception e) {
        e.printStackTrace();
        System.exit(3);
      }
    }).start();
    BufferedReader in = new BufferedReader(new InputStreamReader(System.in));
    String line;
    while ((line = in.readLine()) != null && !line.trim().equals("quit")) {
      SwingUtilities.invokeAndWait(() -> {
        for (Frame f : Frame.getFrames()) {
          if (f.isShowing()) System.out.println("SPY-WINDOW\t" + f.getTitle());
          dump(f);
        }
        System.out.println("SPY-END");
        System.out.flush();
      });
    }
    System.exit(0);
  }

  static void dump(Component c) {
    if (c instanceof JTable) {
      TableModel m = ((JTable) c).getModel();
      StringBuilder h = new StringBuilder("SPY-COLUMNS");
      for (int j = 0; j < m.getColumnCount(); j++) h.append('\t').append(m.getColumnName(j));
      System.out.println(h);
      for (int i = 0; i < m.getRowCount(); i++) {
        StringBuilder r = new StringBuilder("SPY-ROW");
        for (int j = 0; j < m.getColumnCount(); j++) r.append('\t').append(m.getValueAt(i, j));
        System.out.println(r);
      }
    }
    if (c instanceof Container)
      for (Component k : ((Container) c).getComponents()) dump(k);
  }
}
