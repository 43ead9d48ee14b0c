<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="CStepper" guid="{c5e1a7d2-0000-4000-8000-cstepper0001}"
  description="Test scaffolding: a plain-C FMU" generationTool="hand-written" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="CStepper" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="decay" value="1"/><Item name="hold" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-6" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="1" causality="parameter" variability="fixed"><Real unit="1/s" start="1"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="3" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="4" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y" valueReference="5" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="6" causality="parameter" variability="fixed"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="steps" valueReference="8" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="9" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="10" causality="parameter" variability="fixed"><String start="cstepper"/></ScalarVariable>
    <ScalarVariable name="enabled" valueReference="11" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="time" valueReference="13" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="x_positive" valueReference="14" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="z" valueReference="15" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="wagon[7].axle[1].right.YQ" valueReference="16" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="bodies" valueReference="17" causality="calculatedParameter" variability="fixed"><Integer/></ScalarVariable>
    <ScalarVariable name="dofs" valueReference="18" causality="calculatedParameter" variability="fixed"><Integer/></ScalarVariable>
    <ScalarVariable name="end_at" valueReference="19" causality="parameter" variability="fixed"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="discard_at" valueReference="20" causality="parameter" variability="fixed"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="odd_logs" valueReference="21" causality="parameter" variability="fixed"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="rate" valueReference="22" causality="calculatedParameter" variability="tunable"><Real/></ScalarVariable>
    <ScalarVariable name="setup.tolerance" valueReference="23" causality="calculatedParameter" variability="fixed"><Real/></ScalarVariable>
    <ScalarVariable name="setup.stop" valueReference="24" causality="calculatedParameter" variability="fixed"><Real/></ScalarVariable>
    <ScalarVariable name="wagon[7].axle[1].curvature" valueReference="25" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="wagon[7].axle[1].left.YQ2m" valueReference="26" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="wagon[7].axle[1].right.YQ2m" valueReference="27" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies="3"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="3"/>
      <Unknown index="14" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="5" dependencies="3"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="11" dependencies="2"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="3"/>
      <Unknown index="14" dependencies="2"/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="23" dependencies="3"/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
