# Prints the values GTKWave reads from a dump at given times, for testbench/tests/vcd.rs.
#
#   CDE_PROBE_TIMES="15 25 ..." xvfb-run -a gtkwave -S probe.tcl FILE.vcd [FILE.gtkw]
#
# Without CDE_PROBE_NAMES: adds every facility of the dump as a trace, shown in hex, and reads them
# all. With CDE_PROBE_NAMES="a b ...": reads those traces as a save file (FILE.gtkw) formatted them.
# Output, one item a line (the test parses nothing else):
#   FACS <n>                       number of facilities in the dump
#   FAC <name>                     every facility, as GTKWave names it (buses get [msb:lsb])
#   ADDED <n>                      traces this script added
#   TRACES <n>                     traces in the wave window
#   TRACE <i> <name> <flags>       each trace: its shown name and display flags (decimal)
#   START <t>                      the time at the left edge of the wave window
#   VAL <time> <name> <value>      a trace's value at a marker set at <time>
#   END
set n [gtkwave::getNumFacs]
puts "FACS $n"
set facs {}
for {set i 0} {$i < $n} {incr i} {
    set f [gtkwave::getFacName $i]
    puts "FAC $f"
    lappend facs $f
}
if {[info exists env(CDE_PROBE_NAMES)]} {
    set names $env(CDE_PROBE_NAMES)
    puts "ADDED 0"
} else {
    set names $facs
    puts "ADDED [gtkwave::addSignalsFromList $names]"
    # Every bus in hex (GTKWave shows short buses in binary by default).
    gtkwave::highlightSignalsFromList $names
    gtkwave::/Edit/Data_Format/Hex
    gtkwave::/Edit/UnHighlight_All
}
set nt [gtkwave::getTotalNumTraces]
puts "TRACES $nt"
for {set i 0} {$i < $nt} {incr i} {
    puts "TRACE $i [gtkwave::getTraceNameFromIndex $i] [gtkwave::getTraceFlagsFromIndex $i]"
}
puts "START [gtkwave::getWindowStartTime]"
set times {}
if {[info exists env(CDE_PROBE_TIMES)]} {
    set times $env(CDE_PROBE_TIMES)
}
foreach t $times {
    gtkwave::setMarker $t
    foreach f $names {
        puts "VAL $t $f [gtkwave::getTraceValueAtMarkerFromName $f]"
    }
}
puts "END"
flush stdout
gtkwave::/File/Quit
