<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="types3"
    instantiationToken="{0b7c3f52-7e1d-4c9a-9d0e-5a2f61c8e3b4}"
    description="Every FMI 3 variable type, an array state and arrays in and out (cosim test FMU)"
    generationTool="cosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="types3"/>
  <CoSimulation modelIdentifier="types3" canHandleVariableCommunicationStepSize="true"
      hasEventMode="false"/>
  <TypeDefinitions>
    <EnumerationType name="Mode">
      <Item name="low" value="1"/><Item name="mid" value="2"/><Item name="high" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3" description="size of the arrays x, ua, ya (1..4)"/>
    <Float64 name="x" valueReference="2" causality="local" variability="continuous" initial="exact" start="1 2 3" description="states"><Dimension valueReference="1"/></Float64>
    <Float64 name="der(x)" valueReference="3" causality="local" variability="continuous" derivative="2"><Dimension valueReference="1"/></Float64>
    <Float64 name="ua" valueReference="4" causality="input" variability="continuous" start="0 0 0"><Dimension valueReference="1"/></Float64>
    <Float64 name="ya" valueReference="5" causality="output" variability="continuous" description="= x"><Dimension valueReference="1"/></Float64>
    <Float32 name="f32_in" valueReference="6" causality="input" variability="continuous" start="0"/>
    <Float32 name="f32_out" valueReference="7" causality="output" variability="continuous" description="3 f32_in"/>
    <Int8 name="i8_in" valueReference="8" causality="input" variability="discrete" start="0"/>
    <UInt8 name="u8_in" valueReference="9" causality="input" variability="discrete" start="0"/>
    <Int16 name="i16_in" valueReference="10" causality="input" variability="discrete" start="0"/>
    <UInt16 name="u16_in" valueReference="11" causality="input" variability="discrete" start="0"/>
    <Int32 name="i32_in" valueReference="12" causality="input" variability="discrete" start="0"/>
    <UInt32 name="u32_in" valueReference="13" causality="input" variability="discrete" start="0"/>
    <Int64 name="i64_in" valueReference="14" causality="input" variability="discrete" start="0"/>
    <UInt64 name="u64_in" valueReference="15" causality="input" variability="discrete" start="0"/>
    <Boolean name="b_in" valueReference="16" causality="input" variability="discrete" start="false" description="rising edge: x = 0"/>
    <Enumeration name="e_in" declaredType="Mode" valueReference="17" causality="input" variability="discrete" start="1"/>
    <Int8 name="i8_out" valueReference="18" causality="output" variability="discrete" description="= i8_in"/>
    <UInt8 name="u8_out" valueReference="19" causality="output" variability="discrete" description="= u8_in"/>
    <Int16 name="i16_out" valueReference="20" causality="output" variability="discrete" description="= i16_in"/>
    <UInt16 name="u16_out" valueReference="21" causality="output" variability="discrete" description="= u16_in"/>
    <Int32 name="i32_out" valueReference="22" causality="output" variability="discrete" description="= i32_in"/>
    <UInt32 name="u32_out" valueReference="23" causality="output" variability="discrete" description="= u32_in"/>
    <Int64 name="i64_out" valueReference="24" causality="output" variability="discrete" description="= i64_in"/>
    <UInt64 name="u64_out" valueReference="25" causality="output" variability="discrete" description="= u64_in"/>
    <Boolean name="b_out" valueReference="26" causality="output" variability="discrete" description="not b_in"/>
    <Enumeration name="e_out" declaredType="Mode" valueReference="27" causality="output" variability="discrete"/>
    <String name="label" valueReference="28" causality="parameter" variability="fixed"><Start value="abc"/></String>
    <Int32 name="label_length" valueReference="29" causality="output" variability="discrete" description="characters in label"/>
    <Binary name="blob" valueReference="30" causality="parameter" variability="fixed"><Start value="0102"/></Binary>
    <UInt64 name="blob_sum" valueReference="31" causality="output" variability="discrete" description="sum of the bytes of blob"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="2"/>
    <Output valueReference="7" dependencies="6"/>
    <Output valueReference="18" dependencies="8"/>
    <Output valueReference="19" dependencies="9"/>
    <Output valueReference="20" dependencies="10"/>
    <Output valueReference="21" dependencies="11"/>
    <Output valueReference="22" dependencies="12"/>
    <Output valueReference="23" dependencies="13"/>
    <Output valueReference="24" dependencies="14"/>
    <Output valueReference="25" dependencies="15"/>
    <Output valueReference="26" dependencies="16"/>
    <Output valueReference="27" dependencies="17"/>
    <Output valueReference="29" dependencies=""/>
    <Output valueReference="31" dependencies=""/>
    <ContinuousStateDerivative valueReference="3" dependencies="2 4 12"/>
    <InitialUnknown valueReference="3" dependencies="2 4 12"/>
    <InitialUnknown valueReference="5" dependencies="2"/>
    <InitialUnknown valueReference="7" dependencies="6"/>
    <InitialUnknown valueReference="18" dependencies="8"/>
    <InitialUnknown valueReference="19" dependencies="9"/>
    <InitialUnknown valueReference="20" dependencies="10"/>
    <InitialUnknown valueReference="21" dependencies="11"/>
    <InitialUnknown valueReference="22" dependencies="12"/>
    <InitialUnknown valueReference="23" dependencies="13"/>
    <InitialUnknown valueReference="24" dependencies="14"/>
    <InitialUnknown valueReference="25" dependencies="15"/>
    <InitialUnknown valueReference="26" dependencies="16"/>
    <InitialUnknown valueReference="27" dependencies="17"/>
    <InitialUnknown valueReference="29" dependencies="28"/>
    <InitialUnknown valueReference="31" dependencies="30"/>
  </ModelStructure>
</fmiModelDescription>
