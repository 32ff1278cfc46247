<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout of a railtwin session: speed and the decimated waveforms (trace topics) of live_view,
     measured (blue) and twin (orange). Start PlotJuggler's ROS 2 topic subscriber and load it. -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="railtwin" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.2;0.2;0.2;0.2;0.2" count="5">
     <DockArea name="speed (m/s)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0" right="30" top="10" bottom="0"/>
       <limitY/>
       <curve name="/measured/odom/twist/twist/linear/x" color="#1f77b4"/>
       <curve name="/sim/odom/twist/twist/linear/x" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="floor/mid z waveform (50 Hz, anti-aliased) (m/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0" right="30" top="3" bottom="0"/>
       <limitY/>
       <curve name="/view/measured/floor/mid/trace/vector/z" color="#1f77b4"/>
       <curve name="/view/sim/floor/mid/trace/vector/z" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="floor/front z waveform (50 Hz, anti-aliased) (m/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0" right="30" top="3" bottom="0"/>
       <limitY/>
       <curve name="/view/measured/floor/front/trace/vector/z" color="#1f77b4"/>
       <curve name="/view/sim/floor/front/trace/vector/z" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="bogie1/frame z waveform (50 Hz, anti-aliased) (m/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0" right="30" top="3" bottom="0"/>
       <limitY/>
       <curve name="/view/measured/bogie1/frame/trace/vector/z" color="#1f77b4"/>
       <curve name="/view/sim/bogie1/frame/trace/vector/z" color="#ff7f0e"/>
      </plot>
     </DockArea>
     <DockArea name="bogie1/axle1 z waveform (50 Hz, anti-aliased) (m/s^2)">
      <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
       <range left="0" right="30" top="3" bottom="0"/>
       <limitY/>
       <curve name="/view/measured/bogie1/axle1/trace/vector/z" color="#1f77b4"/>
       <curve name="/view/sim/bogie1/axle1/trace/vector/z" color="#ff7f0e"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="600"/>
   <selected_topics>
    <topic name="/measured/odom"/>
    <topic name="/sim/odom"/>
    <topic name="/view/measured/floor/mid/trace"/>
    <topic name="/view/sim/floor/mid/trace"/>
    <topic name="/view/measured/floor/front/trace"/>
    <topic name="/view/sim/floor/front/trace"/>
    <topic name="/view/measured/bogie1/frame/trace"/>
    <topic name="/view/sim/bogie1/frame/trace"/>
    <topic name="/view/measured/bogie1/axle1/trace"/>
    <topic name="/view/sim/bogie1/axle1/trace"/>
   </selected_topics>
  </plugin>
 </Plugins>
</root>
