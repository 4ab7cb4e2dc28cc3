<?xml version="1.0" ?>
<commonRoad benchmarkID="ZAM_Malformed-1" commonRoadVersion="2020a" timeStepSize="0.1">
  <lanelet id="1">
    <leftBound>
      <point><x>0.0</x><y>3.5</y></point>
      <point><x>abc</x><y>3.5</y></point>
    </leftBound>
    <rightBound>
      <point><x>0.0</x><y>0.0</y></point>
    </rightBound>
    <successor ref="7"/>
    <adjacentLeft ref="1" drivingDir="sideways"/>
    <laneletType>highway</laneletType>
  </lanelet>
  <dynamicObstacle id="1">
    <type>car</type>
    <shape><rectangle><length>-4.0</length><width>2.0</width></rectangle></shape>
    <initialState>
      <position><point><x>0</x><y>0</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
    <trajectory>
      <state>
        <position><point><x>1</x><y>0</y></point></position>
        <orientation><exact>0</exact></orientation>
        <time><exact>2</exact></time>
      </state>
      <state>
        <position><point><x>2</x><y>0</y></point></position>
        <orientation><exact>0</exact></orientation>
        <time><exact>1</exact></time>
        <colour>red</colour>
      </state>
    </trajectory>
  </dynamicObstacle>
  <planningProblem id="9">
    <initialState>
      <position><point><x>0</x><y>0</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
    <goalState>
      <position><lanelet ref="5"/></position>
    </goalState>
  </planningProblem>
</commonRoad>
