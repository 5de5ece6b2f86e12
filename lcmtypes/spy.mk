# lcm-spy with the project's types: `make spy` builds the Java classes of
# lcmtypes/*.lcm (lcm-gen --java, javac against Debian's liblcm-java) into
# $(SPY_JAR) and starts lcm-spy with it on the classpath, listening on
# SPY_URL (default: $LCM_DEFAULT_URL, else LCM's default). Debian's lcm-spy
# script cannot start on Java 17 (it passes the removed -Xincgc), so the java
# command line is spelled out here. tests/integration/test_lcm_spy.py runs it
# under Xvfb during a run and checks the channels and type names it lists.
SPY_DIR   := $(BUILD)/spy
SPY_JAR   := $(SPY_DIR)/rcs_lcmtypes.jar
SPY_PROBE := $(SPY_DIR)/spy_probe.jar
SPY_CP    := /usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$(SPY_JAR)
SPY_URL   ?= $(LCM_DEFAULT_URL)

$(SPY_JAR): $(LCM_TYPES)
	@rm -rf $(SPY_DIR)/java $(SPY_DIR)/classes && mkdir -p $(SPY_DIR)/java $(SPY_DIR)/classes
	lcm-gen --java --jpath $(SPY_DIR)/java $(LCM_TYPES)
	javac -nowarn -cp /usr/share/java/lcm.jar -d $(SPY_DIR)/classes $$(find $(SPY_DIR)/java -name '*.java')
	jar cf $@ -C $(SPY_DIR)/classes .

$(SPY_PROBE): tests/integration/spy/SpyProbe.java
	@rm -rf $(SPY_DIR)/probe && mkdir -p $(SPY_DIR)/probe
	javac -nowarn -cp /usr/share/java/lcm.jar -d $(SPY_DIR)/probe $<
	jar cf $@ -C $(SPY_DIR)/probe .

.PHONY: spy spy-jar
spy-jar: $(SPY_JAR) $(SPY_PROBE)
spy: $(SPY_JAR)
	java -Djava.net.preferIPv4Stack=true -cp $(SPY_CP) lcm.spy.Spy $(if $(SPY_URL),--lcm-url=$(SPY_URL))

tests: $(SPY_JAR) $(SPY_PROBE)
